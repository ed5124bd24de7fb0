//! A plant typed into a scenario file: the right-hand sides, the output and
//! (optionally) α and β as expressions, parsed once before the run
//! ([`Expression`]) and evaluated at every RK4 stage.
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

use crate::plant::{Plant, PlantFailure, Truth, MAX_PART};
use std::collections::BTreeMap;
use std::sync::OnceLock;

/// The functions an expression may call.
pub const FUNCTIONS: [&str; 11] = [
    "sin", "cos", "tan", "exp", "ln", "sqrt", "abs", "tanh", "atan", "min", "max",
];

/// Names read as constants; no state or parameter may take them.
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

/// The most value slots (states, u, t and parameters).
const MAX_SLOTS: usize = 32;

/// One expression of a plant, parsed and compiled for the per-stage
/// evaluation.
///
/// Grammar (whitespace free): `expr = term (("+" | "-") term)*`,
/// `term = unary (("*" | "/") unary)*`, `unary = ("-" | "+") unary | power`,
/// `power = atom ("^" exponent)?`, `exponent = "-"* atom`,
/// `atom = number | name | name "(" expr ("," expr)* ")" | "(" expr ")"`.
/// So `-x^2` = −(x²), `2^-x` = 2^(−x), and a chain of powers (`a^b^c`) or a
/// negated power after `/` (`a/-x^2`) is refused as ambiguous: readers
/// coming from other tools disagree on them, so they need parentheses.
///
/// The expression is compiled to a tree of closures over the value slots
/// (states, u, t, parameters), with constant subterms folded and `x^2`
/// evaluated as `x·x` (what `powf(x, 2)` returns, correctly rounded). The
/// tree is the only evaluator; `tests/expr_plant.rs` checks it against
/// exmex and against direct Rust evaluation on random expressions and
/// states.
pub struct Expression {
    compiled: Compiled,
}

enum Compiled {
    Slot(usize),
    Tree(Node),
}

impl std::fmt::Debug for Expression {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.compiled {
            Compiled::Slot(i) => write!(f, "Expression(slot {i})"),
            Compiled::Tree(_) => f.write_str("Expression(tree)"),
        }
    }
}

impl Expression {
    /// Parses `src` with the variables `names` (slot i holds `names[i]`);
    /// `field` prefixes the error (`plant.rhs[1]: column 5: …`).
    pub fn parse(field: &str, src: &str, names: &[String]) -> Result<Self, String> {
        let err = |msg: String| format!("{field}: {msg} in `{src}`");
        let tokens = tokenize(src).map_err(err)?;
        if tokens.is_empty() {
            return Err(err("empty expression".into()));
        }
        let mut p = Parser {
            tokens: &tokens,
            pos: 0,
            names,
            end: src.len(),
        };
        let ast = p.expr().map_err(err)?;
        if let Some((col, tok)) = p.peek() {
            return Err(err(format!(
                "column {}: unexpected {} after a complete expression",
                col + 1,
                tok.describe()
            )));
        }
        let compiled = match ast {
            Ast::Var(i) => Compiled::Slot(i),
            ast => Compiled::Tree(lower(ast).into_node()),
        };
        Ok(Self { compiled })
    }

    /// The value at the slots `values` (NaN for a slot index beyond them).
    #[inline]
    pub fn eval(&self, values: &[f64]) -> f64 {
        match &self.compiled {
            Compiled::Slot(i) => values.get(*i).copied().unwrap_or(f64::NAN),
            Compiled::Tree(t) => t(values),
        }
    }
}

/// A parsed expression (before compilation).
#[derive(Clone, Debug)]
enum Ast {
    Num(f64),
    Var(usize),
    Neg(Box<Ast>),
    Bin(char, Box<Ast>, Box<Ast>),
    Call(usize, Vec<Ast>),
}

/// A recursive-descent parser over the tokens; every error carries the
/// column of the token where it was found.
struct Parser<'a> {
    tokens: &'a [(usize, Token)],
    pos: usize,
    names: &'a [String],
    /// The byte length of the source (the column of "end of expression").
    end: usize,
}

impl Parser<'_> {
    fn peek(&self) -> Option<(usize, &Token)> {
        self.tokens.get(self.pos).map(|(c, t)| (*c, t))
    }

    fn peek_op(&self) -> Option<char> {
        match self.peek() {
            Some((_, Token::Op(c))) => Some(*c),
            _ => None,
        }
    }

    fn column(&self) -> usize {
        self.peek().map_or(self.end, |(c, _)| c) + 1
    }

    fn expr(&mut self) -> Result<Ast, String> {
        let mut a = self.term()?;
        while let Some(c @ ('+' | '-')) = self.peek_op() {
            self.pos += 1;
            a = Ast::Bin(c, Box::new(a), Box::new(self.term()?));
        }
        Ok(a)
    }

    fn term(&mut self) -> Result<Ast, String> {
        let mut a = self.unary()?;
        while let Some(c @ ('*' | '/')) = self.peek_op() {
            self.pos += 1;
            if c == '/' && self.negated_power() {
                return Err(format!(
                    "column {}: write `/(-a^b)` with parentheses",
                    self.column()
                ));
            }
            a = Ast::Bin(c, Box::new(a), Box::new(self.unary()?));
        }
        Ok(a)
    }

    /// Whether the next tokens are `-` operand `^`.
    fn negated_power(&self) -> bool {
        matches!(self.tokens.get(self.pos), Some((_, Token::Op('-'))))
            && matches!(
                self.tokens.get(self.pos + 1),
                Some((_, Token::Ident(_) | Token::Number(_)))
            )
            && matches!(self.tokens.get(self.pos + 2), Some((_, Token::Op('^'))))
    }

    fn unary(&mut self) -> Result<Ast, String> {
        match self.peek_op() {
            Some('-') => {
                self.pos += 1;
                Ok(Ast::Neg(Box::new(self.unary()?)))
            }
            Some('+') => {
                self.pos += 1;
                self.unary()
            }
            _ => self.power(),
        }
    }

    fn power(&mut self) -> Result<Ast, String> {
        let base = self.atom()?;
        if self.peek_op() != Some('^') {
            return Ok(base);
        }
        self.pos += 1;
        let mut negations = 0;
        while self.peek_op() == Some('-') {
            self.pos += 1;
            negations += 1;
        }
        let mut exponent = self.atom()?;
        if self.peek_op() == Some('^') {
            return Err(format!(
                "column {}: `a^b^c` is ambiguous; write (a^b)^c or a^(b^c)",
                self.column()
            ));
        }
        for _ in 0..negations {
            exponent = Ast::Neg(Box::new(exponent));
        }
        Ok(Ast::Bin('^', Box::new(base), Box::new(exponent)))
    }

    fn atom(&mut self) -> Result<Ast, String> {
        let col = self.column();
        let Some((_, tok)) = self.peek() else {
            return Err(format!(
                "column {col}: the expression ends where an operand is expected"
            ));
        };
        let tok = tok.clone();
        self.pos += 1;
        match tok {
            Token::Number(v) => Ok(Ast::Num(v)),
            Token::Op('(') => {
                let inner = self.expr()?;
                self.close(col)?;
                Ok(inner)
            }
            Token::Ident(id) if self.peek_op() == Some('(') => {
                let f = FUNCTIONS.iter().position(|f| *f == id).ok_or_else(|| {
                    format!(
                        "column {col}: unknown function `{id}` (functions: {})",
                        FUNCTIONS.join(", ")
                    )
                })?;
                self.pos += 1;
                let mut args = vec![self.expr()?];
                while self.peek_op() == Some(',') {
                    self.pos += 1;
                    args.push(self.expr()?);
                }
                self.close(col)?;
                if args.len() != arity(f) {
                    return Err(format!(
                        "column {col}: `{}` takes {} argument(s), got {}",
                        FUNCTIONS[f],
                        arity(f),
                        args.len()
                    ));
                }
                Ok(Ast::Call(f, args))
            }
            Token::Ident(id) => match self.names.iter().position(|n| *n == id) {
                Some(i) => Ok(Ast::Var(i)),
                None => match id.as_str() {
                    "e" | "E" => Ok(Ast::Num(std::f64::consts::E)),
                    "pi" | "PI" | "π" => Ok(Ast::Num(std::f64::consts::PI)),
                    "tau" | "TAU" => Ok(Ast::Num(std::f64::consts::TAU)),
                    _ => Err(format!(
                        "column {col}: unknown variable `{id}` (variables: {})",
                        self.names.join(", ")
                    )),
                },
            },
            tok => Err(format!(
                "column {col}: expected an operand, found {}",
                tok.describe()
            )),
        }
    }

    /// The `)` that closes the `(` at column `open`.
    fn close(&mut self, open: usize) -> Result<(), String> {
        match self.peek() {
            Some((_, Token::Op(')'))) => {
                self.pos += 1;
                Ok(())
            }
            Some((c, Token::Op(','))) => {
                Err(format!("column {}: `,` outside a function call", c + 1))
            }
            Some((c, tok)) => Err(format!(
                "column {}: expected `)` (for the `(` at column {open}), found {}",
                c + 1,
                tok.describe()
            )),
            None => Err(format!("column {open}: the parenthesis `(` is not closed")),
        }
    }
}

/// The number of arguments of function `index`.
fn arity(index: usize) -> usize {
    if matches!(FUNCTIONS[index], "min" | "max") {
        2
    } else {
        1
    }
}

/// The one-argument function `index` of [`FUNCTIONS`].
fn function1(index: usize) -> fn(f64) -> f64 {
    match FUNCTIONS[index] {
        "sin" => f64::sin,
        "cos" => f64::cos,
        "tan" => f64::tan,
        "exp" => f64::exp,
        "ln" => f64::ln,
        "sqrt" => f64::sqrt,
        "abs" => f64::abs,
        "tanh" => f64::tanh,
        _ => f64::atan,
    }
}

/// A compiled expression node: a closure over the value slots.
type Node = Box<dyn Fn(&[f64]) -> f64 + Send + Sync>;

/// A compiled subterm: slots and constants are kept apart so that binary
/// nodes read them inline instead of calling a child closure.
enum Leaf {
    Var(usize),
    Num(f64),
    Node(Node),
}

impl Leaf {
    fn into_node(self) -> Node {
        match self {
            Leaf::Var(i) => Box::new(move |v: &[f64]| v[i]),
            Leaf::Num(c) => Box::new(move |_: &[f64]| c),
            Leaf::Node(n) => n,
        }
    }
}

/// A binary node with specialised leaves. `$op` is a
/// `fn(f64, f64) -> f64`-shaped closure.
macro_rules! binary {
    ($a:expr, $b:expr, $op:expr) => {{
        let op = $op;
        match ($a, $b) {
            (Leaf::Var(i), Leaf::Var(j)) => Leaf::Node(Box::new(move |v: &[f64]| op(v[i], v[j]))),
            (Leaf::Var(i), Leaf::Num(c)) => Leaf::Node(Box::new(move |v: &[f64]| op(v[i], c))),
            (Leaf::Num(c), Leaf::Var(j)) => Leaf::Node(Box::new(move |v: &[f64]| op(c, v[j]))),
            (Leaf::Num(c), Leaf::Num(d)) => Leaf::Num(op(c, d)),
            (Leaf::Node(x), Leaf::Var(j)) => Leaf::Node(Box::new(move |v: &[f64]| op(x(v), v[j]))),
            (Leaf::Node(x), Leaf::Num(c)) => Leaf::Node(Box::new(move |v: &[f64]| op(x(v), c))),
            (Leaf::Var(i), Leaf::Node(y)) => Leaf::Node(Box::new(move |v: &[f64]| op(v[i], y(v)))),
            (Leaf::Num(c), Leaf::Node(y)) => Leaf::Node(Box::new(move |v: &[f64]| op(c, y(v)))),
            (Leaf::Node(x), Leaf::Node(y)) => Leaf::Node(Box::new(move |v: &[f64]| op(x(v), y(v)))),
        }
    }};
}

/// A unary node (constants folded).
fn unary(a: Leaf, op: fn(f64) -> f64) -> Leaf {
    match a {
        Leaf::Num(c) => Leaf::Num(op(c)),
        Leaf::Var(i) => Leaf::Node(Box::new(move |v: &[f64]| op(v[i]))),
        Leaf::Node(x) => Leaf::Node(Box::new(move |v: &[f64]| op(x(v)))),
    }
}

/// Compiles a parsed expression (left operand before right, as written).
fn lower(ast: Ast) -> Leaf {
    match ast {
        Ast::Num(c) => Leaf::Num(c),
        Ast::Var(i) => Leaf::Var(i),
        Ast::Neg(a) => unary(lower(*a), |x| -x),
        Ast::Bin('^', a, b) if matches!(*b, Ast::Num(e) if e == 2.0) => unary(lower(*a), |x| x * x),
        Ast::Bin(op, a, b) => {
            let (a, b) = (lower(*a), lower(*b));
            match op {
                '+' => binary!(a, b, |x: f64, y: f64| x + y),
                '-' => binary!(a, b, |x: f64, y: f64| x - y),
                '*' => binary!(a, b, |x: f64, y: f64| x * y),
                '/' => binary!(a, b, |x: f64, y: f64| x / y),
                _ => binary!(a, b, |x: f64, y: f64| x.powf(y)),
            }
        }
        Ast::Call(f, mut args) => {
            if arity(f) == 1 {
                let a = args.pop().map_or(Leaf::Num(f64::NAN), lower);
                return unary(a, function1(f));
            }
            let b = args.pop().map_or(Leaf::Num(f64::NAN), lower);
            let a = args.pop().map_or(Leaf::Num(f64::NAN), lower);
            if FUNCTIONS[f] == "min" {
                binary!(a, b, |x: f64, y: f64| x.min(y))
            } else {
                binary!(a, b, |x: f64, y: f64| x.max(y))
            }
        }
    }
}

/// A token (position = byte offset, reported 1-based).
#[derive(Clone, Debug, PartialEq)]
enum Token {
    Ident(String),
    Number(f64),
    Op(char),
}

impl Token {
    /// The token as an error message names it.
    fn describe(&self) -> String {
        match self {
            Self::Ident(id) => format!("`{id}`"),
            Self::Number(v) => format!("the number `{v}`"),
            Self::Op(c) => format!("`{c}`"),
        }
    }
}

/// Splits an expression into tokens (numbers in decimal or scientific
/// notation, names, operators and parentheses).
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

/// An expression plant, parsed and checked. Its state is the user's states
/// plus the time t (last entry), so that `t` may appear in the equations
/// while the integrator stays autonomous.
#[derive(Debug)]
pub struct ExprPlant {
    n: usize,
    rho: usize,
    rhs: Vec<Expression>,
    output: Expression,
    alpha: Option<Expression>,
    beta: Option<Expression>,
    initial: Vec<f64>,
    /// Parameter values, in slot order after the states, u and t.
    parameters: Vec<f64>,
    /// The first non-finite evaluation, reported after the run.
    failure: OnceLock<PlantFailure>,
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
        if n + 2 + spec.parameters.len() > MAX_SLOTS {
            return Err(format!(
                "plant.states/parameters: at most {} states and parameters together",
                MAX_SLOTS - 2
            ));
        }
        let mut names: Vec<String> = spec.states.clone();
        names.push("u".into());
        names.push("t".into());
        names.extend(spec.parameters.keys().cloned());
        let rhs = spec
            .rhs
            .iter()
            .enumerate()
            .map(|(i, e)| Expression::parse(&format!("plant.rhs[{i}]"), e, &names))
            .collect::<Result<Vec<_>, _>>()?;
        let output = Expression::parse("plant.output", &spec.output, &names)?;
        let alpha = spec
            .alpha
            .as_ref()
            .map(|e| Expression::parse("plant.alpha", e, &names))
            .transpose()?;
        let beta = spec
            .beta
            .as_ref()
            .map(|e| Expression::parse("plant.beta", e, &names))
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
    fn values(&self, z: &[f64], u: f64, buf: &mut [f64; MAX_SLOTS]) -> usize {
        let n = self.n;
        buf[..n].copy_from_slice(&z[..n]);
        buf[n] = u;
        buf[n + 1] = z[n];
        let k = n + 2 + self.parameters.len();
        buf[n + 2..k].copy_from_slice(&self.parameters);
        k
    }

    fn eval(&self, c: &Expression, z: &[f64], u: f64) -> f64 {
        let mut buf = [0.0; MAX_SLOTS];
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

    fn fail(&self, what: &str, z: &[f64], u: f64) {
        let _ = self.failure.set(PlantFailure {
            message: format!(
                "{what} turned non-finite at t = {} s (state {:?})",
                z[self.n],
                &z[..self.n]
            ),
            state_abs_max: z[..self.n].iter().fold(u.abs(), |m, v| m.max(v.abs())),
        });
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
        let mut buf = [0.0; MAX_SLOTS];
        let k = self.values(z, u, &mut buf);
        for (i, (d, c)) in dz.iter_mut().zip(&self.rhs).enumerate() {
            *d = c.eval(&buf[..k]);
            // A non-finite value from finite inputs is the expression's
            // (ln of a negative, a division by zero); from a diverged state
            // it is the loop's, and the run reports that itself.
            if !d.is_finite() && buf[..k].iter().all(|v| v.is_finite()) {
                self.fail(&format!("plant.rhs[{i}]"), z, u);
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
    fn failure(&self) -> Option<PlantFailure> {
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
        Expression::parse("f", src, &names).map(|c| c.eval(&[x]))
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
