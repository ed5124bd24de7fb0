//! Bad scenario files and logs give clear errors naming the field or line; a failed run writes nothing; replaying a simulated log
//! reproduces the controller that produced it.
mod common;
use common::tmp_dir;
use ddfl::sim::cli::{run, Cli, Command};
use ddfl::sim::replay::{read_log, replay};
use ddfl::sim::scenario::Scenario;

const GOOD: &str = r#"
name = "t1"
duration = 2.0
[plant]
name = "paper"
delta = 1.0
perturbation = "0.3sin"
[controller]
rho = 2
m = 3
l = 8
T = 0.02
gains = [-20.0, -10.0]
"#;

#[test]
fn scenario_errors_name_the_field_and_expected_values() {
    assert!(Scenario::from_toml(GOOD).is_ok());
    let cases = [
        (GOOD.replace("name = \"paper\"", "name = \"papr\""), "paper"),
        (GOOD.replace("T = 0.02", "T = -0.02"), "controller.T"),
        (
            GOOD.replace("gains = [-20.0, -10.0]", "gains = [-20.0]"),
            "controller.gains",
        ),
        (
            GOOD.replace("m = 3", "m = 17"),
            "supported: rho=1: m in 2..=16",
        ),
        (GOOD.replace("gains =", "gainz ="), "gainz"),
        (GOOD.replace("l = 8", "l = 5"), "controller.l"),
        (
            GOOD.replace("l = 8", "l = 8\nbeta_sign = 2"),
            "beta_sign: expected 1 or -1",
        ),
        (
            GOOD.replace(
                "l = 8",
                "l = 8\nexcitation = { kind = \"prbs\", std_dev = 1.0 }",
            ),
            "prbs",
        ),
        (GOOD.replace("rho = 2", "rho = 3"), "controller.rho"),
        (
            GOOD.replace("perturbation = \"0.3sin\"", "perturbation = \"sin\""),
            "0.3sin",
        ),
        (GOOD.replace("duration = 2.0", "durashun = 2.0"), "durashun"),
        (
            format!("{GOOD}\n[simulation]\ndelay = 1.5\n"),
            "simulation.delay",
        ),
    ];
    for (text, needle) in cases {
        let err = Scenario::from_toml(&text).unwrap_err();
        assert!(
            err.contains(needle),
            "error `{err}` does not mention `{needle}`"
        );
    }
}

#[test]
fn a_failed_run_writes_nothing() {
    let dir = tmp_dir("test-fail");
    let file = dir.join("bad.toml");
    std::fs::write(&file, GOOD.replace("T = 0.02", "T = 0.0")).unwrap();
    let out = dir.join("out");
    let err = run(Cli {
        out: out.clone(),
        command: Some(Command::Scenario { file }),
    })
    .unwrap_err();
    assert!(format!("{err:#}").contains("controller.T"));
    assert!(!out.exists());
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        1,
        "only the scenario file remains"
    );
}

#[test]
fn log_errors_carry_line_numbers() {
    let e = read_log("t,y\n0,1\n0.02,1\n").unwrap_err().to_string();
    assert!(e.contains("missing column `u`"), "{e}");
    let e = read_log("t,y,u\n0,1,0\n0.02,abc,0\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("line 3") && e.contains("`y`") && e.contains("abc"),
        "{e}"
    );
    let e = read_log("t,y,u\n0,1,0\n0.02,1,0\n0.04,1,0\n0.07,1,0\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 5") && e.contains("non-uniform"), "{e}");
    let (s, t) = read_log("u,t,y,extra\n0,0,1,x\n0,0.02,,x\n0,0.04,1,x\n").unwrap();
    assert_eq!(s.len(), 3);
    assert!(s[1].y.is_none(), "an empty y is a missed sample");
    assert!((t - 0.02).abs() < 1e-12);
}

#[test]
fn replaying_a_simulated_log_reproduces_the_controller() {
    let r = Scenario::paper_case(1, 0.02, 1).run_ddfl().unwrap();
    let mut log = String::from("t,y,u\n");
    for x in &r.trace.records {
        log.push_str(&format!("{},{:e},{:e}\n", x.t, x.y_meas.unwrap(), x.rep.u));
    }
    let dir = tmp_dir("test-replay");
    let path = dir.join("rig.csv");
    std::fs::write(&path, log).unwrap();
    let out = dir.join("rig_replay.csv");
    let n = replay(&path, None, &out).unwrap();
    assert_eq!(n, r.trace.records.len());
    let mut rd = csv::Reader::from_path(&out).unwrap();
    let header = rd.headers().unwrap().clone();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (ic, ib) = (col("u_commanded"), col("beta_hat"));
    for (rec, x) in rd.records().map(Result::unwrap).zip(&r.trace.records) {
        let commanded: f64 = rec[ic].parse().unwrap();
        // The same controller on the same data commands the same u (the log
        // has the values to 17 significant digits).
        assert!(
            (commanded - x.rep.u).abs() <= 1e-9 * (1.0 + x.rep.u.abs()),
            "t = {}",
            x.t
        );
        if let Some(b) = x.rep.beta_hat {
            let bb: f64 = rec[ib].parse().unwrap();
            assert!((bb - b).abs() <= 1e-9);
        }
    }
}

#[test]
fn shipped_scenarios_are_valid_and_run() {
    // The family (scenarios/family/) is run by tests/study.rs.
    for entry in std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios")).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            continue;
        }
        let s = Scenario::from_toml(&std::fs::read_to_string(&path).unwrap())
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let r = s.run_ddfl().unwrap();
        assert!(!r.metrics.u_non_finite, "{}", path.display());
        assert!(
            r.metrics.xi_norm_max_last_third < 0.1,
            "{}: {:?}",
            path.display(),
            r.metrics
        );
    }
}
