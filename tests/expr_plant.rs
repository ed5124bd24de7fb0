//! Plants typed into scenario files (`[plant] name = "expr"`): the paper's
//! plant as equations gives the built-in plant's trace; a plant that is not
//! among the built-ins runs; bad equations are errors that name the field,
//! and a failed run writes nothing. Results carry their role in file names.
mod common;
use common::tmp_dir;
use ddfl::sim::cli::{run, Cli, Command};
use ddfl::sim::scenario::{Role, Scenario};
use std::path::PathBuf;

fn scenario(file: &str) -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(file);
    Scenario::from_toml(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The same floating-point operations in the same order (the expression
/// parser evaluates left to right, like the Rust code), so the traces agree
/// to rounding; 1e-12 leaves room for a libm power against a product.
#[test]
fn paper_plant_as_equations_gives_the_builtin_trace() {
    let typed = scenario("case1_expr.toml");
    let builtin = Scenario::paper_case(1, 0.02, 1);
    let (a, b) = (typed.run_all().unwrap(), builtin.run_all().unwrap());
    assert_eq!(a.len(), 3);
    for (ra, rb) in a.iter().zip(&b) {
        assert_eq!(ra.role, rb.role);
        assert_eq!(ra.trace.records.len(), rb.trace.records.len());
        let mut worst = 0.0f64;
        for (x, y) in ra.trace.records.iter().zip(&rb.trace.records) {
            worst = worst
                .max((x.y_true - y.y_true).abs())
                .max((x.rep.u - y.rep.u).abs() / (1.0 + y.rep.u.abs()))
                .max((x.truth.alpha - y.truth.alpha).abs())
                .max((x.truth.beta - y.truth.beta).abs());
            for i in 0..2 {
                worst = worst.max((x.truth.eta[i] - y.truth.eta[i]).abs());
            }
        }
        eprintln!("{:?}: max difference {worst:e}", ra.role);
        assert!(worst <= 1e-12, "{:?}: {worst:e}", ra.role);
    }
}

/// A Rayleigh oscillator in the zero dynamics, β = 1.5 + 0.2 cos x₁: ξ is
/// held in a small neighbourhood (α depends on η, so not at 0) and η stays
/// on the limit cycle (amplitude ≈ 2).
#[test]
fn a_plant_that_is_not_built_in_runs_from_its_equations() {
    let s = scenario("rayleigh.toml");
    let r = s.run_ddfl().unwrap();
    let m = &r.metrics;
    eprintln!("{m:?}");
    assert!(m.refusal.is_none() && !m.u_non_finite);
    // β(ξ) ∈ [1.3, 1.7]: the identified β̂ lies within O(T) of that range.
    assert!((1.2..1.8).contains(&m.beta_hat), "beta_hat {}", m.beta_hat);
    assert!(
        m.xi_norm_max_last_third < 0.01,
        "{}",
        m.xi_norm_max_last_third
    );
    assert!(m.eta_norm_min_last_half > 1.0 && m.eta_norm_max_last_half < 3.0);
}

const GOOD: &str = r#"
name = "e1"
duration = 2.0
[plant]
name = "expr"
states = ["x1", "x2", "e1", "e2"]
relative_degree = 2
rhs = ["x2", "-sin(x1) + 2*x2 + e1^2 + 2*u", "e2", "-e1 + 0.5*(1 - e1^2)*e2 + x1"]
output = "x1"
alpha = "-sin(x1) + 2*x2 + e1^2"
beta = "2"
initial = [1.0, 0.0, 2.5, 0.0]
[controller]
rho = 2
m = 3
l = 8
T = 0.02
gains = [-20.0, -10.0]
"#;

#[test]
fn bad_equations_are_errors_that_name_the_field() {
    assert!(Scenario::from_toml(GOOD).is_ok());
    let cases = [
        (
            GOOD.replace("2*x2 + e1^2 + 2*u", "2*x2 + e1^2 +* 2*u"),
            "plant.rhs[1]",
        ),
        (
            GOOD.replace("+ x1\"]", "+ x3\"]"),
            "plant.rhs[3]: column 27: unknown variable `x3`",
        ),
        (
            GOOD.replace("-sin(x1) + 2*x2 +", "-sinn(x1) + 2*x2 +"),
            "column 2: unknown function `sinn`",
        ),
        (
            GOOD.replace("\"e2\", ", ""),
            "plant.rhs: expected 4 equations",
        ),
        (
            GOOD.replace("relative_degree = 2", "relative_degree = 3"),
            "plant.relative_degree",
        ),
        (
            GOOD.replace("relative_degree = 2", "relative_degree = 5"),
            "plant.relative_degree",
        ),
        (
            GOOD.replace("output = \"x1\"", "output = \"x2\""),
            "plant.output",
        ),
        (
            GOOD.replace("initial = [1.0, 0.0, 2.5, 0.0]", "initial = [1.0, 0.0]"),
            "plant.initial",
        ),
        (
            GOOD.replace("2*x2 + e1^2 + 2*u", "2*x2 + ln(-x1) + 2*u"),
            "plant.rhs[1]",
        ),
        (
            GOOD.replace("beta = \"2\"\n", "")
                .replace("[controller]", "[baselines]\noracle = true\n[controller]"),
            "baselines.oracle",
        ),
        (GOOD.replace("states = [", "stats = ["), "stats"),
        (
            GOOD.replace("e1^2 + 2*u", "e1^2 + k*u").replace(
                "[controller]",
                "[plant.parameters]\nk = \"two\"\n[controller]",
            ),
            "plant",
        ),
    ];
    for (text, needle) in cases {
        let err = Scenario::from_toml(&text).unwrap_err();
        assert!(
            err.contains(needle),
            "error `{err}` does not mention `{needle}`"
        );
    }
    // Parameters are named constants.
    let p = GOOD
        .replace("e1^2 + 2*u", "e1^2 + k*u")
        .replace("beta = \"2\"", "beta = \"k\"")
        .replace("[controller]", "[plant.parameters]\nk = 2.0\n[controller]");
    let a = Scenario::from_toml(&p).unwrap().run_ddfl().unwrap();
    let b = Scenario::from_toml(GOOD).unwrap().run_ddfl().unwrap();
    assert_eq!(a.metrics.beta_hat, b.metrics.beta_hat);
}

/// sqrt(x1 − 0.5) is finite at the start (x1 = 1) and turns NaN from finite
/// inputs once the loop drives x1 below 0.5: the run fails naming the
/// equation and the time, and the output folder is not created.
#[test]
fn a_value_that_turns_non_finite_fails_the_run_and_writes_nothing() {
    let dir = tmp_dir("expr-nonfinite");
    let file = dir.join("s.toml");
    let text = GOOD
        .replace("2*x2 + e1^2 + 2*u", "2*x2 + e1^2 + 2*u + 0*sqrt(x1 - 0.5)")
        .replace("duration = 2.0", "duration = 5.0");
    std::fs::write(&file, text).unwrap();
    let out = dir.join("out");
    let err = run(Cli {
        out: out.clone(),
        command: Some(Command::Scenario { file }),
    })
    .unwrap_err();
    let msg = format!("{err:#}");
    assert!(
        msg.contains("plant.rhs[1] turned non-finite at t = "),
        "{msg}"
    );
    assert!(!out.exists());
}

/// With the oracle off and ADRC on, the ADRC trace is `<name>_adrc.csv`
/// (it used to be written as `_oracle` by position).
#[test]
fn output_files_are_named_by_role() {
    let dir = tmp_dir("expr-roles");
    let file = dir.join("s.toml");
    std::fs::write(
        &file,
        format!("{GOOD}\n[baselines]\noracle = false\nadrc_omega_o = 50.0\n"),
    )
    .unwrap();
    let out = dir.join("out");
    run(Cli {
        out: out.clone(),
        command: Some(Command::Scenario { file: file.clone() }),
    })
    .unwrap();
    let mut files: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(files, ["e1.csv", "e1_adrc.csv", "summary.json"]);
    let summary: String = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("\"role\": \"adrc\"") && !summary.contains("\"role\": \"oracle\""));
    let s = Scenario::from_toml(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let roles: Vec<Role> = s.run_all().unwrap().iter().map(|r| r.role).collect();
    assert_eq!(roles, [Role::Ddfl, Role::Adrc]);
}

/// The expression plant's one evaluator against two references, on random
/// expressions and states: direct Rust evaluation of the same tree, and
/// exmex (an independent parser and evaluator) on the fully parenthesized
/// text. Same operations in the same order, so they agree to rounding; the
/// tolerance, 1e-12 relative, leaves room for `x^2` evaluated as x·x against
/// powf and for exmex's own evaluation order inside a parenthesis.
mod random_expressions {
    use ddfl::sim::plants::Expression;
    use exmex::prelude::*;
    use proptest::prelude::*;

    #[derive(Clone, Debug)]
    enum E {
        Num(f64),
        Var(usize),
        Neg(Box<E>),
        Bin(char, Box<E>, Box<E>),
        F1(&'static str, Box<E>),
    }

    const F1: [&str; 8] = ["sin", "cos", "tan", "exp", "sqrt", "abs", "tanh", "atan"];

    fn leaf() -> impl Strategy<Value = E> {
        prop_oneof![
            (-4.0f64..4.0).prop_map(|v| E::Num((v * 8.0).round() / 8.0)),
            (0usize..3).prop_map(E::Var),
        ]
    }

    fn expr() -> impl Strategy<Value = E> {
        leaf().prop_recursive(5, 40, 2, |inner| {
            prop_oneof![
                inner.clone().prop_map(|a| E::Neg(Box::new(a))),
                (
                    prop::sample::select(vec!['+', '-', '*', '/', '^']),
                    inner.clone(),
                    inner.clone()
                )
                    .prop_map(|(c, a, b)| E::Bin(c, Box::new(a), Box::new(b))),
                (prop::sample::select(F1.to_vec()), inner).prop_map(|(f, a)| E::F1(f, Box::new(a))),
            ]
        })
    }

    const NAMES: [&str; 3] = ["x1", "x2", "u"];

    fn text(e: &E) -> String {
        match e {
            E::Num(v) => format!("{v}"),
            E::Var(i) => NAMES[*i].into(),
            E::Neg(a) => format!("(-({}))", text(a)),
            E::Bin(c, a, b) => format!("(({}){c}({}))", text(a), text(b)),
            E::F1(f, a) => format!("{f}({})", text(a)),
        }
    }

    fn direct(e: &E, v: &[f64]) -> f64 {
        match e {
            E::Num(x) => *x,
            E::Var(i) => v[*i],
            E::Neg(a) => -direct(a, v),
            E::Bin(c, a, b) => {
                let (a, b) = (direct(a, v), direct(b, v));
                match c {
                    '+' => a + b,
                    '-' => a - b,
                    '*' => a * b,
                    '/' => a / b,
                    _ => a.powf(b),
                }
            }
            E::F1(f, a) => {
                let a = direct(a, v);
                match *f {
                    "sin" => a.sin(),
                    "cos" => a.cos(),
                    "tan" => a.tan(),
                    "exp" => a.exp(),
                    "sqrt" => a.sqrt(),
                    "abs" => a.abs(),
                    "tanh" => a.tanh(),
                    _ => a.atan(),
                }
            }
        }
    }

    fn agree(a: f64, b: f64) -> bool {
        (a.is_nan() && b.is_nan()) || a == b || (a - b).abs() <= 1e-12 * (1.0 + b.abs())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]
        #[test]
        fn the_compiled_tree_agrees_with_direct_evaluation_and_exmex(
            e in expr(),
            state in prop::array::uniform3(-3.0f64..3.0),
        ) {
            let src = text(&e);
            let names: Vec<String> = NAMES.iter().map(|s| s.to_string()).collect();
            let ours = Expression::parse("f", &src, &names).unwrap().eval(&state);
            let want = direct(&e, &state);
            prop_assert!(agree(ours, want), "{src} at {state:?}: {ours} vs direct {want}");
            let ex = exmex::parse::<f64>(&src).unwrap();
            let picked: Vec<f64> = ex
                .var_names()
                .iter()
                .map(|n| state[NAMES.iter().position(|m| m == n).unwrap()])
                .collect();
            let theirs = ex.eval(&picked).unwrap_or(f64::NAN);
            prop_assert!(agree(ours, theirs), "{src} at {state:?}: {ours} vs exmex {theirs}");
        }
    }
}

/// A typed-in plant without `alpha` and `beta` runs without the oracle by
/// default, and the output says so; `oracle = true` still asks for them.
#[test]
fn a_plant_without_truth_runs_without_the_default_oracle() {
    let no_truth = GOOD
        .replace("alpha = \"-sin(x1) + 2*x2 + e1^2\"\n", "")
        .replace("beta = \"2\"\n", "");
    let s = Scenario::from_toml(&no_truth).unwrap();
    let roles: Vec<Role> = s.run_all().unwrap().iter().map(|r| r.role).collect();
    assert_eq!(roles, [Role::Ddfl, Role::Adrc]);
    assert!(s.oracle_note().unwrap().contains("no oracle baseline"));
    assert!(Scenario::from_toml(GOOD).unwrap().oracle_note().is_none());
    let explicit = no_truth.replace("[controller]", "[baselines]\noracle = true\n[controller]");
    assert!(Scenario::from_toml(&explicit)
        .unwrap_err()
        .contains("baselines.oracle"));
}
