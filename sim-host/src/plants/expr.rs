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

/// One parsed expression, ready for the per-stage evaluation: a plain
/// variable is read directly; anything else is a tree of closures built
/// from a postfix [`Program`] lowered from the validated tokens.
///
/// exmex is the parser of record: it parses every expression (its errors
/// are the syntax errors reported), and at construction the tree is
/// evaluated beside exmex's own evaluation at several points and must agree
/// to rounding (and with the postfix program bit for bit). The tree exists
/// for speed: exmex's evaluation costs about 85 ns per expression here
/// (≈ 20 ns for a bare variable), which made the paper's plant 15.7× slower
/// typed in than built in; the tree makes it 2.7–3.8× (`cargo run
/// --release --example plant_speed`).
enum Compiled {
    Slot(usize),
    Tree(Node),
}

impl std::fmt::Debug for Compiled {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Slot(i) => write!(f, "Slot({i})"),
            Self::Tree(_) => f.write_str("Tree(..)"),
        }
    }
}

impl Compiled {
    #[inline]
    fn eval(&self, values: &[f64]) -> f64 {
        match self {
            Self::Slot(i) => values.get(*i).copied().unwrap_or(f64::NAN),
            Self::Tree(t) => t(values),
        }
    }
}

/// The deepest evaluation stack a program may need.
const MAX_DEPTH: usize = 32;

/// The most value slots (states, u, t and parameters).
const MAX_SLOTS: usize = 32;

/// One instruction of a [`Program`] (postfix order).
#[derive(Clone, Copy, Debug)]
enum Instr {
    Num(f64),
    Var(usize),
    Add,
    Sub,
    Mul,
    Div,
    Pow,
    /// x^2 as x·x (exactly what powf(x, 2) returns, correctly rounded).
    Square,
    Neg,
    Fn1(fn(f64) -> f64),
    Min,
    Max,
}

/// A postfix program with its verified stack depth and variable slots.
#[derive(Debug)]
struct Program {
    code: Vec<Instr>,
}

impl Program {
    /// Evaluates on the value slots. The depth and every slot were checked
    /// when the program was built, so the stack never over- or underflows.
    fn eval(&self, values: &[f64]) -> f64 {
        let mut st = [0.0f64; MAX_DEPTH];
        let mut sp = 0usize;
        macro_rules! bin {
            (|$a:ident, $b:ident| $e:expr) => {{
                sp -= 1;
                let ($a, $b) = (st[sp - 1], st[sp]);
                st[sp - 1] = $e;
            }};
        }
        for ins in &self.code {
            match *ins {
                Instr::Num(v) => {
                    st[sp] = v;
                    sp += 1;
                }
                Instr::Var(i) => {
                    st[sp] = values[i];
                    sp += 1;
                }
                Instr::Neg => st[sp - 1] = -st[sp - 1],
                Instr::Square => st[sp - 1] = st[sp - 1] * st[sp - 1],
                Instr::Fn1(f) => st[sp - 1] = f(st[sp - 1]),
                Instr::Add => bin!(|a, b| a + b),
                Instr::Sub => bin!(|a, b| a - b),
                Instr::Mul => bin!(|a, b| a * b),
                Instr::Div => bin!(|a, b| a / b),
                Instr::Pow => bin!(|a, b| a.powf(b)),
                Instr::Min => bin!(|a, b| a.min(b)),
                Instr::Max => bin!(|a, b| a.max(b)),
            }
        }
        st[0]
    }
}

/// A compiled expression node: a closure over the value slots.
type Node = Box<dyn Fn(&[f64]) -> f64 + Send + Sync>;

/// A leaf of the closure tree, kept apart so that binary nodes can read
/// slots and constants directly instead of calling a child.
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

/// A binary node with specialised leaves (slot or constant operands are
/// read inline). `$op` is a `fn(f64, f64) -> f64`-shaped closure.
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

impl Program {
    /// The program as a tree of closures (the same operations in the same
    /// order, so the same value bit for bit; constant subterms are folded).
    fn to_closure(&self) -> Node {
        let mut st: Vec<Leaf> = Vec::new();
        for ins in &self.code {
            let leaf = match *ins {
                Instr::Num(c) => Leaf::Num(c),
                Instr::Var(i) => Leaf::Var(i),
                Instr::Neg => unary(st.pop().expect("verified depth"), |x| -x),
                Instr::Square => unary(st.pop().expect("verified depth"), |x| x * x),
                Instr::Fn1(f) => unary(st.pop().expect("verified depth"), f),
                bin => {
                    let b = st.pop().expect("verified depth");
                    let a = st.pop().expect("verified depth");
                    match bin {
                        Instr::Add => binary!(a, b, |x: f64, y: f64| x + y),
                        Instr::Sub => binary!(a, b, |x: f64, y: f64| x - y),
                        Instr::Mul => binary!(a, b, |x: f64, y: f64| x * y),
                        Instr::Div => binary!(a, b, |x: f64, y: f64| x / y),
                        Instr::Pow => binary!(a, b, |x: f64, y: f64| x.powf(y)),
                        Instr::Min => binary!(a, b, |x: f64, y: f64| x.min(y)),
                        _ => binary!(a, b, |x: f64, y: f64| x.max(y)),
                    }
                }
            };
            st.push(leaf);
        }
        st.pop().expect("verified: one value").into_node()
    }
}

/// An entry of the operator stack while lowering.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Pending {
    /// A binary operator.
    Bin(char),
    /// A unary minus.
    Neg,
    /// An open parenthesis; `Some(index)` if it opens a function call (the
    /// function's index in [`FUNCTIONS`]).
    Open(Option<usize>),
}

/// Binding strength: + − 1, * / 2, unary minus 3, ^ 4 (so −x^2 = −(x²)).
fn precedence(p: Pending) -> u8 {
    match p {
        Pending::Bin('+' | '-') => 1,
        Pending::Bin('*' | '/') => 2,
        Pending::Neg => 3,
        Pending::Bin(_) => 4,
        Pending::Open(_) => 0,
    }
}

fn instr_of(p: Pending) -> Option<Instr> {
    Some(match p {
        Pending::Bin('+') => Instr::Add,
        Pending::Bin('-') => Instr::Sub,
        Pending::Bin('*') => Instr::Mul,
        Pending::Bin('/') => Instr::Div,
        Pending::Bin('^') => Instr::Pow,
        Pending::Neg => Instr::Neg,
        _ => return None,
    })
}

fn function_instr(index: usize) -> Instr {
    match FUNCTIONS[index] {
        "sin" => Instr::Fn1(f64::sin),
        "cos" => Instr::Fn1(f64::cos),
        "tan" => Instr::Fn1(f64::tan),
        "exp" => Instr::Fn1(f64::exp),
        "ln" => Instr::Fn1(f64::ln),
        "sqrt" => Instr::Fn1(f64::sqrt),
        "abs" => Instr::Fn1(f64::abs),
        "tanh" => Instr::Fn1(f64::tanh),
        "atan" => Instr::Fn1(f64::atan),
        "min" => Instr::Min,
        _ => Instr::Max,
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

/// Lowers validated tokens to a postfix program (shunting-yard), checking
/// the argument counts and the stack depth.
fn lower(tokens: &[(usize, Token)], names: &[String]) -> Result<Program, String> {
    let mut code = Vec::new();
    let mut ops: Vec<Pending> = Vec::new();
    // Per open function call: the arguments seen so far.
    let mut args: Vec<usize> = Vec::new();
    let mut expect_operand = true;
    let flush = |ops: &mut Vec<Pending>, code: &mut Vec<Instr>, min_prec: u8, right: bool| {
        while let Some(&top) = ops.last() {
            let p = precedence(top);
            let pops = if right { p > min_prec } else { p >= min_prec };
            if top == Pending::Open(None) || matches!(top, Pending::Open(Some(_))) || !pops {
                break;
            }
            ops.pop();
            if let Some(i) = instr_of(top) {
                code.push(i);
            }
        }
    };
    for (k, (pos, tok)) in tokens.iter().enumerate() {
        let col = pos + 1;
        match tok {
            Token::Number(v) => {
                code.push(Instr::Num(*v));
                expect_operand = false;
            }
            Token::Ident(id) if matches!(tokens.get(k + 1), Some((_, Token::Op('(')))) => {
                let f = FUNCTIONS
                    .iter()
                    .position(|f| f == id)
                    .ok_or_else(|| format!("column {col}: unknown function `{id}`"))?;
                ops.push(Pending::Open(Some(f)));
                args.push(1);
                expect_operand = true;
            }
            Token::Ident(id) => {
                let ins = match names.iter().position(|n| n == id) {
                    Some(i) => Instr::Var(i),
                    None => Instr::Num(match id.as_str() {
                        "e" | "E" => std::f64::consts::E,
                        "pi" | "PI" | "π" => std::f64::consts::PI,
                        "tau" | "TAU" => std::f64::consts::TAU,
                        _ => return Err(format!("column {col}: unknown variable `{id}`")),
                    }),
                };
                code.push(ins);
                expect_operand = false;
            }
            Token::Op('(') => {
                // The `(` of a function call was pushed with its name.
                let is_call = k > 0
                    && matches!(tokens[k - 1].1, Token::Ident(ref id) if FUNCTIONS.contains(&id.as_str()));
                if !is_call {
                    ops.push(Pending::Open(None));
                }
                expect_operand = true;
            }
            Token::Op(')') | Token::Op(',') => {
                flush(&mut ops, &mut code, 1, false);
                match ops.last().copied() {
                    Some(Pending::Open(f)) => {
                        if *tok == Token::Op(',') {
                            match (f, args.last_mut()) {
                                (Some(_), Some(n)) => *n += 1,
                                _ => {
                                    return Err(format!(
                                        "column {col}: `,` outside a function call"
                                    ))
                                }
                            }
                            expect_operand = true;
                            continue;
                        }
                        ops.pop();
                        if let Some(fi) = f {
                            let n = args.pop().unwrap_or(0);
                            if n != arity(fi) {
                                return Err(format!(
                                    "column {col}: `{}` takes {} argument(s), got {n}",
                                    FUNCTIONS[fi],
                                    arity(fi)
                                ));
                            }
                            code.push(function_instr(fi));
                        }
                        expect_operand = false;
                    }
                    _ => {
                        return Err(format!(
                            "column {col}: unbalanced `{}`",
                            if *tok == Token::Op(')') { ')' } else { ',' }
                        ))
                    }
                }
            }
            Token::Op('-') if expect_operand => ops.push(Pending::Neg),
            Token::Op('+') if expect_operand => {}
            Token::Op(c) => {
                let p = Pending::Bin(*c);
                flush(&mut ops, &mut code, precedence(p), *c == '^');
                ops.push(p);
                expect_operand = true;
            }
        }
    }
    while let Some(top) = ops.pop() {
        match instr_of(top) {
            Some(i) => code.push(i),
            None => return Err("unbalanced `(`".into()),
        }
    }
    // The stack depth, and that the program leaves exactly one value.
    let mut depth = 0usize;
    let mut max_depth = 0usize;
    for ins in &code {
        match ins {
            Instr::Num(_) | Instr::Var(_) => depth += 1,
            Instr::Neg | Instr::Square | Instr::Fn1(_) => {
                if depth == 0 {
                    return Err("an operator lacks its operand".into());
                }
            }
            _ => {
                if depth < 2 {
                    return Err("an operator lacks its operand".into());
                }
                depth -= 1;
            }
        }
        max_depth = max_depth.max(depth);
    }
    // x ^ 2 → x·x.
    let mut i = 0;
    while i + 1 < code.len() {
        if let (Instr::Num(v), Instr::Pow) = (code[i], code[i + 1]) {
            if v == 2.0 {
                code.splice(i..i + 2, [Instr::Square]);
            }
        }
        i += 1;
    }
    if depth != 1 || max_depth > MAX_DEPTH {
        return Err(format!(
            "not one value (stack depth {depth}, at most {MAX_DEPTH} nested terms)"
        ));
    }
    Ok(Program { code })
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

/// The index of the `)` that closes the `(` at token `open` (or the end).
fn closing_paren(tokens: &[(usize, Token)], open: usize) -> usize {
    let mut depth = 0;
    let mut j = open;
    while let Some((_, t)) = tokens.get(j) {
        match t {
            Token::Op('(') => depth += 1,
            Token::Op(')') => {
                depth -= 1;
                if depth == 0 {
                    return j;
                }
            }
            _ => {}
        }
        j += 1;
    }
    j
}

/// Whether the `^` at token `k` has an exponent that is itself raised to a
/// power (`a^b^c`; exmex would read it as (a^b)^c).
fn chained_power(tokens: &[(usize, Token)], k: usize) -> bool {
    let mut j = k + 1;
    if matches!(tokens.get(j), Some((_, Token::Op('-')))) {
        j += 1;
    }
    match tokens.get(j) {
        Some((_, Token::Op('('))) => j = closing_paren(tokens, j),
        // A function call: its name, then the parenthesised argument list.
        Some((_, Token::Ident(_))) if matches!(tokens.get(j + 1), Some((_, Token::Op('(')))) => {
            j = closing_paren(tokens, j + 1)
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
    let program = lower(&tokens, names).map_err(err)?;
    let tree = program.to_closure();
    // The program must compute what exmex computes (at a few points with
    // values of both signs and several magnitudes).
    for trial in 0..5 {
        let values: Vec<f64> = (0..names.len())
            .map(|i| {
                0.3 + 0.7 * ((trial * 5 + i * 3) % 7) as f64 / 7.0
                    * if (i + trial) % 2 == 0 { 1.0 } else { -1.0 }
            })
            .collect();
        let picked: Vec<f64> = slots.iter().map(|&i| values[i]).collect();
        let reference = ex.eval(&picked).unwrap_or(f64::NAN);
        let ours = tree(&values);
        if ours.to_bits() != program.eval(&values).to_bits() && !ours.is_nan() {
            return Err(err(
                "internal: the closure tree and the program disagree".into()
            ));
        }
        let agree = (ours - reference).abs() <= 1e-12 * (1.0 + reference.abs())
            || (ours.is_nan() && reference.is_nan())
            || ours == reference;
        if !agree {
            return Err(err(format!(
                "internal: the lowered program gives {ours} where exmex gives {reference}"
            )));
        }
    }
    Ok(Compiled::Tree(tree))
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
    fn values(&self, z: &[f64], u: f64, buf: &mut [f64; MAX_SLOTS]) -> usize {
        let n = self.n;
        buf[..n].copy_from_slice(&z[..n]);
        buf[n] = u;
        buf[n + 1] = z[n];
        let k = n + 2 + self.parameters.len();
        buf[n + 2..k].copy_from_slice(&self.parameters);
        k
    }

    fn eval(&self, c: &Compiled, z: &[f64], u: f64) -> f64 {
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
        let mut buf = [0.0; MAX_SLOTS];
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
