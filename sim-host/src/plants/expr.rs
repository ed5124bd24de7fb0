//! A plant typed into a scenario file: the right-hand sides, the output and
//! (optionally) α and β as expressions, parsed once before the run with
//! [exmex](https://crates.io/crates/exmex) (MIT OR Apache-2.0) and evaluated
//! at every RK4 stage.
//!
//! ```toml
//! [plant]
//! name = "expr"
//! states = ["x1", "x2", "e1", "e2"]          # ξ first (ξ₁ = y), then η
//! relative_degree = 2
//! rhs = ["x2", "-sin(x1) + 2*x2 + e1^2 + 2*u", "e2", "-e1 + 0.5*(1 - e1^2)*e2 + x1"]
//! output = "x1"
//! alpha = "-sin(x1) + 2*x2 + e1^2"            # optional: ground truth for reports and the oracle
//! beta = "2"                                  # optional
//! initial = [1.0, 0.0, 2.5, 0.0]
//! [plant.parameters]                          # optional named constants
//! ```
//!
//! Expressions: numbers (`2`, `0.5`, `1e-3`), `+ − * / ^` and parentheses,
//! the functions sin, cos, tan, exp, ln, sqrt, abs, tanh, atan, min, max,
//! and the variables: the states, `u`, `t` (s) and the parameters. Powers
//! bind tighter than a unary minus, as in mathematics: `-x^2` = −(x²);
//! after `/` or `^` such a term needs parentheses (`a/(-x^2)`), and so does
//! a chain of powers (`(a^b)^c` or `a^(b^c)`, not `a^b^c`).
//!
//! Errors name the field (`plant.rhs[1]`), and the column in the
//! expression where one is known: a typo, an unknown variable or function,
//! a wrong number of equations, a relative degree that does not fit the
//! states, a first-ρ−1 right-hand side that is not the chain ξ̇ᵢ = ξᵢ₊₁, and
//! (during the run) a value that turns non-finite.

use crate::plant::{Plant, Truth, MAX_PART};
use exmex::prelude::*;
use std::collections::BTreeMap;
use std::sync::OnceLock;

/// The functions an expression may call.
pub const FUNCTIONS: [&str; 11] = [
    "sin", "cos", "tan", "exp", "ln", "sqrt", "abs", "tanh", "atan", "min", "max",
];

/// Names exmex reads as constants; no state or parameter may take them.
const CONSTANTS: [&str; 7] = ["e", "E", "pi", "PI", "π", "tau", "TAU"];

/// The `[plant]` table of an expression plant (`name = "expr"`).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExprSpec {
    /// State names: ξ₁ … ξ_ρ first (ξ₁ = y), then η.
    pub states: Vec<String>,
    /// Relative degree ρ (1 ≤ ρ ≤ 4, n − ρ ≤ 4).
    pub relative_degree: usize,
    /// ż, one expression per state.
    pub rhs: Vec<String>,
    /// y (must equal the first state: the plant is in normal form).
    pub output: String,
    /// α(ξ, η) = L_f^ρ h, for the reports and the oracle baseline.
    #[serde(default)]
    pub alpha: Option<String>,
    /// β(ξ, η) = L_g L_f^{ρ−1} h, likewise.
    #[serde(default)]
    pub beta: Option<String>,
    /// Initial state, one value per state.
    pub initial: Vec<f64>,
    /// Named constants usable in the expressions.
    #[serde(default)]
    pub parameters: BTreeMap<String, f64>,
}

/// One parsed expression: a plain variable is read directly; anything else
/// is an exmex expression whose variables (in exmex's order) are gathered
/// from the value slots.
#[derive(Debug)]
enum Compiled {
    Slot(usize),
    /// Boxed: exmex's flat expression keeps its nodes inline (≈ 20 kB).
    Expr {
        ex: Box<FlatEx<f64>>,
        slots: Vec<usize>,
    },
}

/// The most variables one expression may use.
const MAX_VARS: usize = 32;

impl Compiled {
    #[inline]
    fn eval(&self, values: &[f64]) -> f64 {
        match self {
            Self::Slot(i) => values[*i],
            Self::Expr { ex, slots } => {
                let mut buf = [0.0; MAX_VARS];
                for (b, s) in buf.iter_mut().zip(slots) {
                    *b = values[*s];
                }
                ex.eval(&buf[..slots.len()]).unwrap_or(f64::NAN)
            }
        }
    }
}

/// A token of the pre-check (position = byte offset, reported 1-based).
#[derive(Clone, Debug, PartialEq)]
enum Token {
    Ident(String),
    Number(f64),
    Op(char),
}

/// Splits an expression into tokens; numbers in scientific notation are
/// read here (exmex reads `e` as Euler's number).
fn tokenize(src: &str) -> Result<Vec<(usize, Token)>, String> {
    let chars: Vec<(usize, char)> = src.char_indices().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let (pos, c) = chars[i];
        if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || c == '.' {
            let start = i;
            while i < chars.len() && (chars[i].1.is_ascii_digit() || chars[i].1 == '.') {
                i += 1;
            }
            if i < chars.len() && matches!(chars[i].1, 'e' | 'E') {
                let mut j = i + 1;
                if j < chars.len() && matches!(chars[j].1, '+' | '-') {
                    j += 1;
                }
                if j < chars.len() && chars[j].1.is_ascii_digit() {
                    while j < chars.len() && chars[j].1.is_ascii_digit() {
                        j += 1;
                    }
                    i = j;
                }
            }
            let end = chars.get(i).map_or(src.len(), |c| c.0);
            let text = &src[pos..end];
            let v: f64 = text
                .parse()
                .map_err(|_| format!("column {}: `{text}` is not a number", start + 1))?;
            out.push((pos, Token::Number(v)));
        } else if c.is_alphabetic() || c == '_' {
            while i < chars.len() && (chars[i].1.is_alphanumeric() || chars[i].1 == '_') {
                i += 1;
            }
            let end = chars.get(i).map_or(src.len(), |c| c.0);
            out.push((pos, Token::Ident(src[pos..end].to_string())));
        } else if "+-*/^(),".contains(c) {
            out.push((pos, Token::Op(c)));
            i += 1;
        } else {
            return Err(format!("column {}: unexpected character `{c}`", pos + 1));
        }
    }
    Ok(out)
}

/// Whether token `k` is a unary minus directly before `operand ^`.
fn negated_power(tokens: &[(usize, Token)], k: usize) -> bool {
    let unary = k == 0 || matches!(tokens[k - 1].1, Token::Op(c) if c != ')');
    unary
        && matches!(
            tokens.get(k + 1),
            Some((_, Token::Ident(_) | Token::Number(_)))
        )
        && matches!(tokens.get(k + 2), Some((_, Token::Op('^'))))
}

/// Whether the `^` at token `k` has an exponent that is itself raised to a
/// power (`a^b^c`; exmex would read it as (a^b)^c).
fn chained_power(tokens: &[(usize, Token)], k: usize) -> bool {
    let mut j = k + 1;
    if matches!(tokens.get(j), Some((_, Token::Op('-')))) {
        j += 1;
    }
    match tokens.get(j) {
        Some((_, Token::Op('('))) => {
            let mut depth = 0;
            while let Some((_, t)) = tokens.get(j) {
                match t {
                    Token::Op('(') => depth += 1,
                    Token::Op(')') => {
                        depth -= 1;
                        if depth == 0 {
                            break;
                        }
                    }
                    _ => {}
                }
                j += 1;
            }
        }
        // A function call: its name, then the parenthesised argument list.
        Some((_, Token::Ident(_))) if matches!(tokens.get(j + 1), Some((_, Token::Op('(')))) => {
            return chained_power(tokens, j) || {
                let mut depth = 0;
                let mut i = j + 1;
                while let Some((_, t)) = tokens.get(i) {
                    match t {
                        Token::Op('(') => depth += 1,
                        Token::Op(')') => {
                            depth -= 1;
                            if depth == 0 {
                                break;
                            }
                        }
                        _ => {}
                    }
                    i += 1;
                }
                matches!(tokens.get(i + 1), Some((_, Token::Op('^'))))
            };
        }
        _ => {}
    }
    matches!(tokens.get(j + 1), Some((_, Token::Op('^'))))
}

/// Parses `src` for `field` with the variables `names` (slot i = names[i]).
fn compile(field: &str, src: &str, names: &[String]) -> Result<Compiled, String> {
    let err = |msg: String| format!("{field}: {msg} in `{src}`");
    let tokens = tokenize(src).map_err(err)?;
    if tokens.is_empty() {
        return Err(err("empty expression".into()));
    }
    // Pre-checks with positions: unknown functions and variables, and the
    // ambiguous unary minus before a power.
    for (k, (pos, tok)) in tokens.iter().enumerate() {
        let next_is_paren = matches!(tokens.get(k + 1), Some((_, Token::Op('('))));
        match tok {
            Token::Ident(id) if next_is_paren && !FUNCTIONS.contains(&id.as_str()) => {
                return Err(err(format!(
                    "column {}: unknown function `{id}` (functions: {})",
                    pos + 1,
                    FUNCTIONS.join(", ")
                )));
            }
            Token::Ident(id)
                if !next_is_paren && !names.contains(id) && !CONSTANTS.contains(&id.as_str()) =>
            {
                return Err(err(format!(
                    "column {}: unknown variable `{id}` (variables: {})",
                    pos + 1,
                    names.join(", ")
                )));
            }
            Token::Op('^') if chained_power(&tokens, k) => {
                return Err(err(format!(
                    "column {}: `a^b^c` is ambiguous; write (a^b)^c or a^(b^c)",
                    pos + 1
                )));
            }
            Token::Op('-')
                if negated_power(&tokens, k)
                    && k > 0
                    && matches!(tokens[k - 1].1, Token::Op('/' | '^')) =>
            {
                return Err(err(format!(
                    "column {}: write `/(-a^b)` or `^(-a^b)` with parentheses",
                    pos + 1
                )));
            }
            _ => {}
        }
    }
    if let [(_, Token::Ident(id))] = tokens.as_slice() {
        if let Some(i) = names.iter().position(|n| n == id) {
            return Ok(Compiled::Slot(i));
        }
    }
    // Rebuild the text for exmex with every number in plain decimal form
    // (Rust's Display of an f64 never uses an exponent and round-trips).
    // A unary minus before a power is written (-1)*: exmex binds a unary
    // minus tighter than ^, mathematics the other way round (-x^2 = -(x²)).
    let mut text = String::new();
    for (k, (_, tok)) in tokens.iter().enumerate() {
        match tok {
            Token::Ident(id) => text.push_str(id),
            Token::Number(v) => text.push_str(&format!("({v})")),
            Token::Op('-') if negated_power(&tokens, k) => text.push_str("(-1)*"),
            Token::Op(c) => text.push(*c),
        }
        text.push(' ');
    }
    let ex = exmex::parse::<f64>(&text).map_err(|e| err(format!("{e}")))?;
    let slots = ex
        .var_names()
        .iter()
        .map(|v| {
            names
                .iter()
                .position(|n| n == v)
                .ok_or_else(|| err(format!("unknown variable `{v}`")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    if slots.len() > MAX_VARS {
        return Err(err(format!("more than {MAX_VARS} variables")));
    }
    Ok(Compiled::Expr {
        ex: Box::new(ex),
        slots,
    })
}

/// An expression plant, parsed and checked. Its state is the user's states
/// plus the time t (last entry), so that `t` may appear in the equations
/// while the integrator stays autonomous.
#[derive(Debug)]
pub struct ExprPlant {
    n: usize,
    rho: usize,
    rhs: Vec<Compiled>,
    output: Compiled,
    alpha: Option<Compiled>,
    beta: Option<Compiled>,
    initial: Vec<f64>,
    /// Parameter values, in slot order after the states, u and t.
    parameters: Vec<f64>,
    /// The first non-finite evaluation, reported after the run.
    failure: OnceLock<String>,
}

impl ExprPlant {
    /// Parses and checks `spec`. Errors name the field.
    pub fn new(spec: &ExprSpec) -> Result<Self, String> {
        let n = spec.states.len();
        if n == 0 {
            return Err("plant.states: expected at least one state".into());
        }
        let mut seen = std::collections::BTreeSet::new();
        for s in spec.states.iter().chain(spec.parameters.keys()) {
            let ok = tokenize(s).is_ok_and(|t| matches!(t.as_slice(), [(_, Token::Ident(_))]));
            if !ok || ["u", "t"].contains(&s.as_str()) || CONSTANTS.contains(&s.as_str()) {
                return Err(format!(
                    "plant.states/parameters: `{s}` is not a usable name (a letter then letters, digits or _; not u, t, e, pi or tau)"
                ));
            }
            if FUNCTIONS.contains(&s.as_str()) {
                return Err(format!("plant.states/parameters: `{s}` is a function name"));
            }
            if !seen.insert(s.clone()) {
                return Err(format!("plant.states/parameters: `{s}` is defined twice"));
            }
        }
        let rho = spec.relative_degree;
        if !(1..=MAX_PART.min(n)).contains(&rho) || n - rho > MAX_PART {
            return Err(format!(
                "plant.relative_degree: expected 1 <= rho <= min(4, {n} states) with at most 4 internal states, got {rho}"
            ));
        }
        if spec.rhs.len() != n {
            return Err(format!(
                "plant.rhs: expected {n} equations (one per state), got {}",
                spec.rhs.len()
            ));
        }
        if spec.initial.len() != n {
            return Err(format!(
                "plant.initial: expected {n} values (one per state), got {}",
                spec.initial.len()
            ));
        }
        if let Some(i) = spec.initial.iter().position(|v| !v.is_finite()) {
            return Err(format!("plant.initial[{i}]: expected a finite value"));
        }
        if let Some((k, _)) = spec.parameters.iter().find(|(_, v)| !v.is_finite()) {
            return Err(format!("plant.parameters.{k}: expected a finite value"));
        }
        let mut names: Vec<String> = spec.states.clone();
        names.push("u".into());
        names.push("t".into());
        names.extend(spec.parameters.keys().cloned());
        let rhs = spec
            .rhs
            .iter()
            .enumerate()
            .map(|(i, e)| compile(&format!("plant.rhs[{i}]"), e, &names))
            .collect::<Result<Vec<_>, _>>()?;
        let output = compile("plant.output", &spec.output, &names)?;
        let alpha = spec
            .alpha
            .as_ref()
            .map(|e| compile("plant.alpha", e, &names))
            .transpose()?;
        let beta = spec
            .beta
            .as_ref()
            .map(|e| compile("plant.beta", e, &names))
            .transpose()?;
        let plant = Self {
            n,
            rho,
            rhs,
            output,
            alpha,
            beta,
            initial: spec.initial.clone(),
            parameters: spec.parameters.values().copied().collect(),
            failure: OnceLock::new(),
        };
        plant.check_normal_form(spec)?;
        Ok(plant)
    }

    /// The value slots: states, u, t, parameters.
    fn values(&self, z: &[f64], u: f64, buf: &mut [f64; 64]) -> usize {
        let n = self.n;
        buf[..n].copy_from_slice(&z[..n]);
        buf[n] = u;
        buf[n + 1] = z[n];
        let k = n + 2 + self.parameters.len();
        buf[n + 2..k].copy_from_slice(&self.parameters);
        k
    }

    fn eval(&self, c: &Compiled, z: &[f64], u: f64) -> f64 {
        let mut buf = [0.0; 64];
        let k = self.values(z, u, &mut buf);
        c.eval(&buf[..k])
    }

    /// Numerical checks of the normal form at the initial state and at
    /// perturbed states: y = ξ₁, ξ̇ᵢ = ξᵢ₊₁ for i < ρ, u enters ξ̇_ρ, and
    /// every expression is finite there.
    fn check_normal_form(&self, spec: &ExprSpec) -> Result<(), String> {
        let n = self.n;
        let mut z = self.initial.clone();
        z.push(0.0);
        for trial in 0..4 {
            if trial > 0 {
                for (i, v) in z.iter_mut().take(n).enumerate() {
                    *v = self.initial[i] + 0.1 * ((trial * 7 + i * 3) % 5) as f64 - 0.2;
                }
            }
            let y = self.eval(&self.output, &z, 0.0);
            if !y.is_finite() || (y - z[0]).abs() > 1e-12 * (1.0 + z[0].abs()) {
                return Err(format!(
                    "plant.output: `{}` must be the first state `{}` (y = xi1 in normal form)",
                    spec.output, spec.states[0]
                ));
            }
            for i in 0..self.rho - 1 {
                let v = self.eval(&self.rhs[i], &z, 1.0);
                if (v - z[i + 1]).abs() > 1e-12 * (1.0 + z[i + 1].abs()) {
                    return Err(format!(
                        "plant.relative_degree: rhs[{i}] = `{}` must be `{}` (normal form: d xi{}/dt = xi{}) for relative degree {}",
                        spec.rhs[i],
                        spec.states[i + 1],
                        i + 1,
                        i + 2,
                        self.rho
                    ));
                }
            }
            for (i, c) in self.rhs.iter().enumerate() {
                let v = self.eval(c, &z, 0.0);
                if !v.is_finite() {
                    return Err(format!(
                        "plant.rhs[{i}]: `{}` is not finite at the state {:?}",
                        spec.rhs[i],
                        &z[..n]
                    ));
                }
            }
        }
        let r = self.rho - 1;
        let gain = self.eval(&self.rhs[r], &z, 1.0) - self.eval(&self.rhs[r], &z, 0.0);
        if !(gain.is_finite() && gain != 0.0) {
            return Err(format!(
                "plant.relative_degree: u does not enter rhs[{r}] = `{}` (relative degree {})",
                spec.rhs[r], self.rho
            ));
        }
        Ok(())
    }

    fn fail(&self, what: &str, z: &[f64]) {
        let _ = self.failure.set(format!(
            "{what} turned non-finite at t = {} s (state {:?})",
            z[self.n],
            &z[..self.n]
        ));
    }
}

impl Plant for ExprPlant {
    fn name(&self) -> &'static str {
        "expr"
    }
    fn dim(&self) -> usize {
        self.n + 1
    }
    fn internal_dim(&self) -> usize {
        self.n - self.rho
    }
    fn relative_degree(&self) -> usize {
        self.rho
    }
    fn rhs(&self, z: &[f64], u: f64, dz: &mut [f64]) {
        let mut buf = [0.0; 64];
        let k = self.values(z, u, &mut buf);
        for (i, (d, c)) in dz.iter_mut().zip(&self.rhs).enumerate() {
            *d = c.eval(&buf[..k]);
            // A non-finite value from finite inputs is the expression's
            // (ln of a negative, a division by zero); from a diverged state
            // it is the loop's, and the run reports that itself.
            if !d.is_finite() && buf[..k].iter().all(|v| v.is_finite()) {
                self.fail(&format!("plant.rhs[{i}]"), z);
            }
        }
        dz[self.n] = 1.0;
    }
    fn output(&self, z: &[f64]) -> f64 {
        self.eval(&self.output, z, 0.0)
    }
    fn truth(&self, z: &[f64]) -> Truth {
        let mut t = Truth {
            alpha: self
                .alpha
                .as_ref()
                .map_or(f64::NAN, |c| self.eval(c, z, 0.0)),
            beta: self
                .beta
                .as_ref()
                .map_or(f64::NAN, |c| self.eval(c, z, 0.0)),
            ..Truth::default()
        };
        t.xi[..self.rho].copy_from_slice(&z[..self.rho]);
        t.eta[..self.n - self.rho].copy_from_slice(&z[self.rho..self.n]);
        t
    }
    fn initial_state(&self) -> Vec<f64> {
        let mut z = self.initial.clone();
        z.push(0.0);
        z
    }
    fn failure(&self) -> Option<String> {
        self.failure.get().cloned()
    }
    fn has_truth(&self) -> bool {
        self.alpha.is_some() && self.beta.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eval(src: &str, x: f64) -> Result<f64, String> {
        let names = vec!["x".to_string()];
        compile("f", src, &names).map(|c| c.eval(&[x]))
    }

    #[test]
    fn precedence_numbers_and_functions_are_mathematical() {
        assert_eq!(eval("-x^2", 2.0), Ok(-4.0));
        assert_eq!(eval("3 - x^2", 2.0), Ok(-1.0));
        assert_eq!(eval("(-x)^2", 2.0), Ok(4.0));
        assert_eq!(eval("2*-x^2", 3.0), Ok(-18.0));
        assert_eq!(eval("x^(2^3)", 2.0), Ok(256.0));
        assert_eq!(eval("(x^2)^3", 2.0), Ok(64.0));
        assert_eq!(eval("2^-x", 2.0), Ok(0.25));
        for chained in ["x^2^3", "x^(2)^3", "x^-2^3", "x^sin(x)^2"] {
            let e = eval(chained, 2.0).unwrap_err();
            assert!(e.contains("a^b^c"), "{chained}: {e}");
        }
        assert_eq!(eval("1e-3*x + 2.5E2", 2.0), Ok(250.002));
        assert_eq!(eval("min(x, 1) + max(x, 1)", 2.0), Ok(3.0));
        let f = eval(
            "sin(x) + cos(x) + tan(x) + exp(x) + ln(x) + sqrt(x) + abs(-x) + tanh(x) + atan(x)",
            0.7,
        )
        .unwrap();
        let x: f64 = 0.7;
        let want =
            x.sin() + x.cos() + x.tan() + x.exp() + x.ln() + x.sqrt() + x + x.tanh() + x.atan();
        assert!((f - want).abs() < 1e-14, "{f} vs {want}");
        assert_eq!(eval("x", 5.0), Ok(5.0));
    }

    #[test]
    fn errors_give_the_field_and_the_column() {
        let e = eval("2*y + 1", 0.0).unwrap_err();
        assert!(e.starts_with("f: column 3: unknown variable `y`"), "{e}");
        let e = eval("1 + sinh(x)", 0.0).unwrap_err();
        assert!(e.contains("column 5: unknown function `sinh`"), "{e}");
        let e = eval("x/-x^2", 0.0).unwrap_err();
        assert!(e.contains("column 3"), "{e}");
        assert!(eval("x +* 2", 0.0).unwrap_err().starts_with("f: "));
        assert!(eval("(x", 0.0).unwrap_err().contains("parenthes"));
        assert!(eval("x # 2", 0.0)
            .unwrap_err()
            .contains("column 3: unexpected character `#`"));
    }
}
