//! One parser for scheme arguments (`subdiv::scheme_args`)
//! behind `refine --mu/--beta0`, `render --overlay/--overlay-mu`, `analyze`
//! and the library; rationals such as `1/10` are read the same everywhere.

use crate::support::cli_support;
use cli_support::*;
use subdiv::scheme_args::{parse_real, parse_scheme, SchemeArg};
use subdiv::Scheme;

#[test]
fn render_overlay_takes_rationals() {
    let d = tempdir();
    let f = put(d.path(), "in.csv", &curve_csv(10));
    // Curves are plotted on the CPU: no GPU adapter needed.
    ok(
        d.path(),
        &[
            "render",
            "--input",
            &f,
            "--boundary",
            "trim",
            "--levels",
            "2",
            "--backend",
            "cpu",
            "--overlay",
            "P(1,0,1/10)",
            "--overlay",
            "T(9/4)",
            "--overlay-mu",
            "0,1/20",
            "--output",
            "c.png",
        ],
    );
    assert!(d.path().join("c.png").is_file());
}

#[test]
fn refine_reads_a_rational_as_its_decimal() {
    let d = tempdir();
    let f = put(d.path(), "in.csv", &curve_csv(10));
    for (flags, out) in [(["--mu", "1/10"], "a.csv"), (["--mu", "0.1"], "b.csv")] {
        let mut a = vec!["refine", "--input", &f, "--levels", "2", "--output", out];
        a.extend(flags);
        ok(d.path(), &a);
    }
    assert_eq!(
        std::fs::read(d.path().join("a.csv")).unwrap(),
        std::fs::read(d.path().join("b.csv")).unwrap()
    );
}

#[test]
fn analyze_reads_mu_exactly() {
    let d = tempdir();
    let r = ok(
        d.path(),
        &[
            "analyze", "--m", "1", "--n", "0", "--mu", "1/10", "--max-l", "2", "--json",
        ],
    );
    assert!(r.stdout.contains("1/10"), "{}", r.stdout);
}

#[test]
fn the_library_parser() {
    let a = SchemeArg::parse("overlay", "P(1,0,1/10)").unwrap();
    let SchemeArg::Binary { m, n, mu } = &a else {
        panic!("{a:?}")
    };
    assert_eq!((*m, *n, mu.value), (1, 0, 0.1));
    let exact = mu
        .exact
        .as_ref()
        .map(|r| (r.numer().to_string(), r.denom().to_string()));
    assert_eq!(exact, Some(("1".into(), "10".into())));
    assert_eq!(a.scheme().unwrap(), Scheme::binary(1, 0, 0.1).unwrap());
    assert_eq!(
        parse_scheme("overlay", "T(6)").unwrap(),
        Scheme::ternary(6.0).unwrap()
    );
    assert_eq!(parse_real("mu", "-1/16").unwrap().value, -0.0625);
    let e = parse_scheme("overlay", "P(1,0)").unwrap_err().to_string();
    assert!(e.contains("three arguments"), "{e}");
}
