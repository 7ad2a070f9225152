//! Outputs as transactions: a multi-file output
//! is replaced whole or not at all, a replaced file keeps its mode, a
//! symlinked output is written through, a failed rename is rolled back, and a
//! streamed output larger than the free space is refused before writing.

use crate::support::cli_support;

use cli_support::*;
use std::fs;
use std::os::unix::fs::PermissionsExt;
use std::path::Path;
use subdiv::io::{fault, Staged};

fn table3() -> String {
    format!("{}/assets/table3.csv", env!("CARGO_MANIFEST_DIR"))
}

/// Points of assets/table3.csv (its lines less the header).
fn table3_points() -> usize {
    fs::read_to_string(table3()).unwrap().lines().count() - 1
}

/// `refine` of table3 by `levels` levels on `backend`, every level into
/// `lv/` and the last into `o.csv`.
fn all_levels<'a>(t3: &'a str, levels: &'a str, backend: &'a str) -> [&'a str; 11] {
    [
        "refine",
        "--input",
        t3,
        "--levels",
        levels,
        "--all-levels",
        "lv",
        "--output",
        "o.csv",
        "--backend",
        backend,
    ]
}

/// The files `names` in `d`, each to hold `NEW <name>`, staged for one commit.
fn staged(d: &Path, names: &[&'static str]) -> Staged {
    let mut s = Staged::new();
    for &n in names {
        s.add(&d.join(n), |w: &mut dyn std::io::Write| {
            w.write_all(format!("NEW {n}\n").as_bytes())
                .map_err(|e| subdiv::Error::io("write", n, e))
        })
        .unwrap();
    }
    s
}

/// Files other than the ones a test made: temporaries or backups left behind.
fn strays(dir: &Path) -> Vec<String> {
    tree(dir)
        .into_iter()
        .map(|p| p.display().to_string())
        .filter(|p| p.contains(".subdiv-"))
        .collect()
}

#[test]
fn all_levels_with_a_directory_in_the_way_keeps_every_old_level() {
    let t = tempdir();
    let d = t.path();
    fs::create_dir_all(d.join("lv/level_3.csv")).unwrap();
    fs::write(d.join("lv/level_1.csv"), "PRE1\n").unwrap();
    fs::write(d.join("lv/level_2.csv"), "PRE2\n").unwrap();
    let t3 = table3();
    let a = all_levels(&t3, "3", "cpu");
    // `fails` checks that every file is byte-for-byte as before and nothing was added.
    fails(d, &a, &["level_3.csv", "directory"]);
    assert_eq!(
        fs::read_to_string(d.join("lv/level_1.csv")).unwrap(),
        "PRE1\n"
    );
    assert_eq!(
        fs::read_to_string(d.join("lv/level_2.csv")).unwrap(),
        "PRE2\n"
    );
}

#[test]
fn an_output_that_is_a_directory_keeps_the_old_levels() {
    let t = tempdir();
    let d = t.path();
    fs::create_dir_all(d.join("lv")).unwrap();
    fs::create_dir_all(d.join("o.csv")).unwrap();
    fs::write(d.join("lv/level_1.csv"), "PRE1\n").unwrap();
    fs::write(d.join("lv/level_2.csv"), "PRE2\n").unwrap();
    let t3 = table3();
    let a = all_levels(&t3, "3", "cpu");
    fails(d, &a, &["o.csv", "directory"]);
    assert_eq!(
        fs::read_to_string(d.join("lv/level_1.csv")).unwrap(),
        "PRE1\n"
    );
}

#[test]
fn all_levels_replaces_every_file_when_it_succeeds() {
    let t = tempdir();
    let d = t.path();
    fs::create_dir_all(d.join("lv")).unwrap();
    fs::write(d.join("lv/level_1.csv"), "PRE1\n").unwrap();
    let t3 = table3();
    ok(d, &all_levels(&t3, "2", "reference"));
    // A periodic binary level doubles the points.
    let n = table3_points();
    assert_eq!(get_csv(&d.join("lv/level_1.csv")).len(), 2 * n);
    assert_eq!(get_csv(&d.join("lv/level_2.csv")).len(), 4 * n);
    assert_eq!(
        get_csv(&d.join("o.csv")),
        get_csv(&d.join("lv/level_2.csv"))
    );
    assert!(strays(d).is_empty(), "{:?}", strays(d));
}

#[test]
fn a_replaced_file_keeps_its_mode() {
    let t = tempdir();
    let d = t.path();
    fs::write(d.join("out.csv"), "OLD\n").unwrap();
    fs::set_permissions(d.join("out.csv"), fs::Permissions::from_mode(0o600)).unwrap();
    fs::write(d.join("ro.csv"), "OLD\n").unwrap();
    fs::set_permissions(d.join("ro.csv"), fs::Permissions::from_mode(0o640)).unwrap();
    let t3 = table3();
    ok(d, &["refine", "--input", &t3, "--output", "out.csv"]);
    ok(d, &["refine", "--input", &t3, "--output", "ro.csv"]);
    for (f, mode) in [("out.csv", 0o600), ("ro.csv", 0o640)] {
        let m = fs::metadata(d.join(f)).unwrap().permissions().mode() & 0o777;
        assert_eq!(m, mode, "{f}: {m:o}");
        assert_ne!(fs::read_to_string(d.join(f)).unwrap(), "OLD\n");
    }
}

#[test]
fn a_symlinked_output_is_written_through() {
    let t = tempdir();
    let d = t.path();
    fs::create_dir_all(d.join("real")).unwrap();
    fs::write(d.join("real/target.csv"), "OLD\n").unwrap();
    fs::set_permissions(d.join("real/target.csv"), fs::Permissions::from_mode(0o600)).unwrap();
    std::os::unix::fs::symlink("real/target.csv", d.join("link.csv")).unwrap();
    // A dangling link creates the file it points to.
    std::os::unix::fs::symlink("real/new.csv", d.join("dangling.csv")).unwrap();
    let t3 = table3();
    ok(d, &["refine", "--input", &t3, "--output", "link.csv"]);
    ok(d, &["refine", "--input", &t3, "--output", "dangling.csv"]);
    for link in ["link.csv", "dangling.csv"] {
        assert!(
            fs::symlink_metadata(d.join(link))
                .unwrap()
                .file_type()
                .is_symlink(),
            "{link}"
        );
    }
    let fine = get_csv(&d.join("real/target.csv"));
    assert_eq!(fine.len(), 2 * table3_points());
    assert_eq!(get_csv(&d.join("real/new.csv")), fine);
    let m = fs::metadata(d.join("real/target.csv"))
        .unwrap()
        .permissions()
        .mode()
        & 0o777;
    assert_eq!(m, 0o600);
    assert!(strays(d).is_empty(), "{:?}", strays(d));
}

#[test]
fn a_failed_rename_restores_the_files_already_replaced() {
    let t = tempdir();
    let d = t.path();
    let names = ["a.csv", "b.csv", "c.csv", "d.csv"];
    fs::write(d.join("a.csv"), "OLD A\n").unwrap();
    fs::write(d.join("c.csv"), "OLD C\n").unwrap();
    fs::set_permissions(d.join("c.csv"), fs::Permissions::from_mode(0o600)).unwrap();
    let before = tree(d);
    // Steps: 4 creates, 4 writes, then per file a backup (existing ones) and a rename.
    for fail_at in 9..=14 {
        fault::arm(Some(fail_at));
        let s = staged(d, &names);
        let e = s.commit().unwrap_err();
        fault::arm(None);
        assert!(e.to_string().contains("injected"), "{e}");
        assert_eq!(tree(d), before, "step {fail_at}");
        assert_eq!(fs::read_to_string(d.join("a.csv")).unwrap(), "OLD A\n");
        assert_eq!(fs::read_to_string(d.join("c.csv")).unwrap(), "OLD C\n");
        let m = fs::metadata(d.join("c.csv")).unwrap().permissions().mode() & 0o777;
        assert_eq!(m, 0o600);
    }
    // Unarmed, the same set goes in whole.
    let s = staged(d, &names);
    s.commit().unwrap();
    for n in names {
        assert_eq!(fs::read_to_string(d.join(n)).unwrap(), format!("NEW {n}\n"));
    }
    assert!(strays(d).is_empty(), "{:?}", strays(d));
    assert_eq!(subdiv::io::cleanup::live_temporaries(), 0);
}

#[test]
fn a_streamed_output_larger_than_the_free_space_is_refused_first() {
    let t = tempdir();
    let d = t.path();
    let avail = fs4::available_space(d).unwrap();
    // A 4-point scalar curve, periodic binary: 4·2^L points of 8 bytes.
    let levels = (64 - (avail / 32).leading_zeros()) as usize + 1;
    assert!(4u64 << levels > avail / 8);
    put(d, "c.csv", "0\n1\n3\n2\n");
    fs::write(d.join("x.npy"), "OLD").unwrap();
    let l = levels.to_string();
    let line = fails(
        d,
        &[
            "refine",
            "--input",
            "c.csv",
            "--levels",
            &l,
            "--memory-budget",
            "16000000",
            "--output",
            "x.npy",
            "--backend",
            "cpu",
        ],
        &["not enough free space", "x.npy", "needs", "free"],
    );
    // 4·2^L f64 values after a 128-byte header.
    let needed = (4u64 << levels) * 8 + 128;
    assert!(line.contains(&format!("needs {needed} bytes")), "{line}");
}
