//! PLY and OBJ writers, read back by small independent readers written here,
//! and the normals checked against planes whose normal is known.

use crate::support::common;
use crate::support::render_util;

use rand::Rng;
use render_util::tempdir;
use std::path::Path;
use subdiv::render::mesh::{write_curves_obj, write_mesh, write_obj, write_ply, Mesh};
use subdiv::render::{Axis, Spacing};
use subdiv::{Curve, Grid};

struct ReadMesh {
    positions: Vec<[f64; 3]>,
    normals: Vec<[f64; 3]>,
    faces: Vec<Vec<usize>>,
}

/// A binary little-endian PLY reader for float vertex properties and
/// uchar/int face lists.
fn read_ply(path: &Path) -> ReadMesh {
    let bytes = std::fs::read(path).unwrap();
    let end = b"end_header\n";
    let h = bytes
        .windows(end.len())
        .position(|w| w == end)
        .expect("end_header")
        + end.len();
    let header = std::str::from_utf8(&bytes[..h]).unwrap();
    let mut lines = header.lines();
    assert_eq!(lines.next(), Some("ply"));
    assert_eq!(lines.next(), Some("format binary_little_endian 1.0"));
    let (mut nv, mut nf, mut props) = (0usize, 0usize, Vec::new());
    let mut in_vertex = false;
    for l in lines {
        let w: Vec<&str> = l.split_whitespace().collect();
        match w.as_slice() {
            ["element", "vertex", n] => {
                nv = n.parse().unwrap();
                in_vertex = true;
            }
            ["element", "face", n] => {
                nf = n.parse().unwrap();
                in_vertex = false;
            }
            ["property", "float", name] if in_vertex => props.push(name.to_string()),
            ["property", "list", "uchar", "int", "vertex_indices"] => {}
            ["comment", ..] | ["end_header"] => {}
            other => panic!("unexpected header line {other:?}"),
        }
    }
    assert_eq!(props, ["x", "y", "z", "nx", "ny", "nz"]);
    let mut at = h;
    let f32_at = |b: &[u8], at: &mut usize| {
        let v = f32::from_le_bytes(b[*at..*at + 4].try_into().unwrap());
        *at += 4;
        v as f64
    };
    let (mut positions, mut normals) = (Vec::new(), Vec::new());
    for _ in 0..nv {
        let v: Vec<f64> = (0..6).map(|_| f32_at(&bytes, &mut at)).collect();
        positions.push([v[0], v[1], v[2]]);
        normals.push([v[3], v[4], v[5]]);
    }
    let mut faces = Vec::new();
    for _ in 0..nf {
        let k = bytes[at] as usize;
        at += 1;
        let f: Vec<usize> = (0..k)
            .map(|j| {
                i32::from_le_bytes(bytes[at + 4 * j..at + 4 * j + 4].try_into().unwrap()) as usize
            })
            .collect();
        at += 4 * k;
        faces.push(f);
    }
    assert_eq!(at, bytes.len(), "trailing bytes after the faces");
    ReadMesh {
        positions,
        normals,
        faces,
    }
}

/// An OBJ reader for v, vn, f a//a and l records (1-based indices).
fn read_obj(path: &Path) -> (ReadMesh, Vec<Vec<usize>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let (mut m, mut lines) = (
        ReadMesh {
            positions: vec![],
            normals: vec![],
            faces: vec![],
        },
        vec![],
    );
    let nums = |w: &[&str]| -> [f64; 3] {
        [
            w[0].parse().unwrap(),
            w[1].parse().unwrap(),
            w[2].parse().unwrap(),
        ]
    };
    for l in text.lines() {
        let w: Vec<&str> = l.split_whitespace().collect();
        match w.first().copied() {
            Some("v") => m.positions.push(nums(&w[1..])),
            Some("vn") => m.normals.push(nums(&w[1..])),
            Some("f") => m.faces.push(
                w[1..]
                    .iter()
                    .map(|t| {
                        let (a, b) = t.split_once("//").expect("v//vn");
                        assert_eq!(a, b, "vertex and normal index differ");
                        a.parse::<usize>().unwrap() - 1
                    })
                    .collect(),
            ),
            Some("l") => lines.push(
                w[1..]
                    .iter()
                    .map(|t| t.parse::<usize>().unwrap() - 1)
                    .collect(),
            ),
            Some("#") | Some("o") | None => {}
            Some(other) => panic!("unexpected OBJ record {other}"),
        }
    }
    (m, lines)
}

fn random_grid(rng: &mut impl Rng, dim: usize) -> Grid {
    let (rows, cols) = (rng.gen_range(2..9), rng.gen_range(2..9));
    let data = (0..rows * cols * dim)
        .map(|_| rng.gen_range(-10.0..10.0))
        .collect();
    Grid::new(rows, cols, dim, data).unwrap()
}

fn check_same(m: &Mesh, r: &ReadMesh, tol: f64) {
    assert_eq!(r.positions.len(), m.rows * m.cols);
    for (a, b) in m
        .positions
        .iter()
        .zip(&r.positions)
        .chain(m.normals.iter().zip(&r.normals))
    {
        for c in 0..3 {
            assert!(
                (a[c] - b[c]).abs() <= tol * a[c].abs().max(1.0),
                "{a:?} vs {b:?}"
            );
        }
    }
    let want: Vec<Vec<usize>> = m
        .quads()
        .map(|q| q.iter().map(|&k| k as usize).collect())
        .collect();
    assert_eq!(r.faces, want);
    assert_eq!(r.faces.len(), (m.rows - 1) * (m.cols - 1));
}

#[test]
fn ply_and_obj_round_trip() {
    let mut rng = common::rng("ply_and_obj_round_trip");
    let dir = tempdir();
    for dim in 1..=3 {
        let g = random_grid(&mut rng, dim);
        let s = Spacing::uniform(0.5, 2.0).unwrap();
        let m = Mesh::from_grid(&g, &s).unwrap();
        let ply = dir.path().join(format!("m{dim}.ply"));
        write_ply(&ply, &m).unwrap();
        check_same(&m, &read_ply(&ply), 1e-6);
        let obj = dir.path().join(format!("m{dim}.obj"));
        write_obj(&obj, &m).unwrap();
        let (r, lines) = read_obj(&obj);
        assert!(lines.is_empty());
        check_same(&m, &r, 0.0);
        // Vertex positions are the data (dim 3), or the spacing and heights.
        let (rr, cc) = (g.rows - 1, g.cols - 1);
        let p = r.positions[rr * g.cols + cc];
        let want = match dim {
            1 => [0.5 * rr as f64, 2.0 * cc as f64, g.point(rr, cc)[0]],
            2 => [g.point(rr, cc)[0], g.point(rr, cc)[1], 0.0],
            _ => [g.point(rr, cc)[0], g.point(rr, cc)[1], g.point(rr, cc)[2]],
        };
        assert_eq!(p, want);
        // write_mesh picks the format by extension.
        let via = dir.path().join(format!("v{dim}.PLY"));
        write_mesh(&via, &m).unwrap();
        assert_eq!(std::fs::read(&via).unwrap(), std::fs::read(&ply).unwrap());
    }
    assert!(write_mesh(
        &dir.path().join("m.stl"),
        &Mesh::from_grid(&random_grid(&mut rng, 1), &Spacing::default()).unwrap()
    )
    .is_err());
}

/// On a plane z = a·x + b·y every normal is ±(−a, −b, 1)/‖·‖, pointing up
/// (+z) for a grid whose rows run along +x and columns along +y.
#[test]
fn normals_of_planes() {
    let mut rng = common::rng("normals_of_planes");
    for _ in 0..20 {
        let (a, b) = (rng.gen_range(-3.0..3.0), rng.gen_range(-3.0..3.0));
        let (rows, cols) = (rng.gen_range(2..7), rng.gen_range(2..7));
        let (dx, dy) = (rng.gen_range(0.1..2.0), rng.gen_range(0.1..2.0));
        let s = Spacing::uniform(dx, dy).unwrap();
        let mut d = Vec::new();
        for r in 0..rows {
            for c in 0..cols {
                d.push(a * dx * r as f64 + b * dy * c as f64);
            }
        }
        let m = Mesh::from_grid(&Grid::new(rows, cols, 1, d).unwrap(), &s).unwrap();
        let l = (a * a + b * b + 1.0).sqrt();
        for n in &m.normals {
            let want = [-a / l, -b / l, 1.0 / l];
            for c in 0..3 {
                assert!(
                    (n[c] - want[c]).abs() < 1e-12,
                    "a={a} b={b}: {n:?} vs {want:?}"
                );
            }
        }
    }
}

#[test]
fn curves_as_obj_polylines() {
    let dir = tempdir();
    let scalar = Curve::scalar(vec![1.0, 4.0, 2.0]).unwrap();
    let plane = Curve::new(2, vec![0.0, 0.0, 1.0, 0.5, 2.0, 3.0, 1.0, 1.0]).unwrap();
    let space = Curve::new(3, vec![0.0, 0.0, 0.0, 1.0, 2.0, 3.0]).unwrap();
    let x = Axis {
        origin: 10.0,
        step: 0.5,
    };
    let path = dir.path().join("c.obj");
    let curves = [
        ("scalar seq".to_string(), &scalar, x),
        ("plane".to_string(), &plane, x),
        ("space".to_string(), &space, x),
    ];
    write_curves_obj(&path, &curves, false).unwrap();
    let (m, lines) = read_obj(&path);
    assert_eq!(
        m.positions[..3],
        [[10.0, 1.0, 0.0], [10.5, 4.0, 0.0], [11.0, 2.0, 0.0]]
    );
    assert_eq!(
        m.positions[3..7],
        [
            [0.0, 0.0, 0.0],
            [1.0, 0.5, 0.0],
            [2.0, 3.0, 0.0],
            [1.0, 1.0, 0.0]
        ]
    );
    assert_eq!(m.positions[7..], [[0.0, 0.0, 0.0], [1.0, 2.0, 3.0]]);
    assert_eq!(lines, vec![vec![0, 1, 2], vec![3, 4, 5, 6], vec![7, 8]]);
    assert!(std::fs::read_to_string(&path)
        .unwrap()
        .contains("o scalar_seq"));
    write_curves_obj(&path, &curves[1..2], true).unwrap();
    let (_, lines) = read_obj(&path);
    assert_eq!(
        lines,
        vec![vec![0, 1, 2, 3, 0]],
        "closed polyline returns to its start"
    );
    assert!(write_curves_obj(&dir.path().join("c.ply"), &curves, false).is_err());
}

/// A curve plot and its mesh are one transaction: whichever write, sync or
/// rename fails, both old files are left exactly as they were (and no
/// temporary); with no failure both are replaced.
#[test]
fn a_picture_and_its_mesh_are_replaced_together_or_not_at_all() {
    use subdiv::io::fault;
    use subdiv::render::job::{render_data, Refinement};
    use subdiv::render::RenderOptions;
    use subdiv::{Backend, Boundary, Data, Scheme};
    let d = tempdir();
    let (png, obj) = (d.path().join("p.png"), d.path().join("p.obj"));
    let input = Curve::new(2, vec![0.0, 0.0, 1.0, 2.0, 2.0, 1.0, 3.0, 3.0]).unwrap();
    let scheme = Scheme::binary(1, 0, 0.1).unwrap();
    let how = Refinement {
        scheme: &scheme,
        levels: 2,
        boundary: Boundary::Trim,
    };
    let data = Data::Curve(input);
    let args = RenderOptions {
        output: png.clone(),
        mesh: Some(obj.clone()),
        size: (200, 150),
        ..RenderOptions::default()
    };
    let old = |p: &Path| std::fs::write(p, format!("OLD {}", p.display())).unwrap();
    let names = || {
        let mut v: Vec<String> = std::fs::read_dir(d.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    old(&png);
    old(&obj);
    fault::arm(None);
    render_data(&args, &data, how, Backend::Reference).unwrap();
    let steps = fault::steps();
    assert!(steps >= 6, "{steps} steps");
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    assert!(std::fs::read_to_string(&obj)
        .unwrap()
        .starts_with("# subdiv curves"));
    for at in 1..=steps {
        old(&png);
        old(&obj);
        fault::arm(Some(at));
        let e = render_data(&args, &data, how, Backend::Reference);
        fault::arm(None);
        assert!(e.is_err(), "step {at} of {steps}: no error");
        assert_eq!(
            std::fs::read_to_string(&png).unwrap(),
            format!("OLD {}", png.display()),
            "step {at}"
        );
        assert_eq!(
            std::fs::read_to_string(&obj).unwrap(),
            format!("OLD {}", obj.display()),
            "step {at}"
        );
        assert_eq!(names(), ["p.obj", "p.png"], "step {at}: temporaries left");
    }
}
