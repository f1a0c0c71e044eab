//! A small expression language for the `implicit` and `parametric` shapes:
//! parsed once, compiled to a postfix program, evaluated generically over
//! f64, [`Interval`] (enclosures) and [`Dual`] numbers (derivatives).
//!
//! **Grammar** (usual precedence; `^` binds tighter than unary minus, so
//! `-x^2` is −(x²); `*` `/` `+` `-` associate to the left):
//! ```text
//! expr    = term   { ("+" | "-") term }
//! term    = unary  { ("*" | "/") unary }
//! unary   = ("-" | "+") unary | power
//! power   = primary [ "^" ["-"] integer ]
//! primary = number | name | name "(" expr { "," expr } ")" | "(" expr ")"
//! ```
//! Numbers are decimal (`2`, `0.5`, `.5`, `1e-3`); names are the
//! variables the shape declares (x, y, z or u, v), `pi` (f64's π), and the
//! functions `sin cos tan exp log sqrt abs` (one argument; `log` is the
//! natural logarithm) and `min max` (two). The exponent of `^` is an
//! integer literal (xⁿ for real n would need a real power, which the
//! enclosures do not cover). `$name` defaults are substituted by the XML
//! loader before the string arrives here, like every attribute.
//!
//! **Errors** name the 1-based column (in characters) inside the expression.
//!
//! **Program.** The parse tree becomes a postfix sequence of [`Op`]s run on
//! a fixed stack of [`MAX_STACK`] entries (no allocation per evaluation);
//! constant subexpressions are folded at compile time.

use std::ops::{Add, Div, Mul, Neg, Sub};

use super::interval::Interval;

/// The deepest stack a program may need.
pub const MAX_STACK: usize = 32;

/// A number the program can run on: f64, [`Interval`], or a [`super::dual::Dual`] of those.
pub trait Number:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    /// The constant x.
    fn from_f64(x: f64) -> Self;
    /// xⁿ, n an integer.
    fn powi(self, n: i32) -> Self;
    /// sin x.
    fn sin(self) -> Self;
    /// cos x.
    fn cos(self) -> Self;
    /// tan x.
    fn tan(self) -> Self;
    /// eˣ.
    fn exp(self) -> Self;
    /// ln x.
    fn ln(self) -> Self;
    /// √x.
    fn sqrt(self) -> Self;
    /// |x|.
    fn abs(self) -> Self;
    /// min(x, y).
    fn min(self, o: Self) -> Self;
    /// max(x, y).
    fn max(self, o: Self) -> Self;
    /// Some(true) where x ≥ 0 for sure, Some(false) where x ≤ 0 for sure,
    /// None where undecided (an interval straddling 0).
    fn sign(self) -> Option<bool>;
    /// An enclosure of both values (intervals: their hull; an f64 never
    /// needs one, as its sign is always decided, and returns itself).
    fn hull(self, o: Self) -> Self;
}

impl Number for f64 {
    #[inline]
    fn from_f64(x: f64) -> Self {
        x
    }
    #[inline]
    fn powi(self, n: i32) -> Self {
        f64::powi(self, n)
    }
    #[inline]
    fn sin(self) -> Self {
        f64::sin(self)
    }
    #[inline]
    fn cos(self) -> Self {
        f64::cos(self)
    }
    #[inline]
    fn tan(self) -> Self {
        f64::tan(self)
    }
    #[inline]
    fn exp(self) -> Self {
        f64::exp(self)
    }
    #[inline]
    fn ln(self) -> Self {
        f64::ln(self)
    }
    #[inline]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline]
    fn min(self, o: Self) -> Self {
        f64::min(self, o)
    }
    #[inline]
    fn max(self, o: Self) -> Self {
        f64::max(self, o)
    }
    #[inline]
    fn sign(self) -> Option<bool> {
        Some(self >= 0.0)
    }
    #[inline]
    fn hull(self, _o: Self) -> Self {
        self
    }
}

impl Number for Interval {
    #[inline]
    fn from_f64(x: f64) -> Self {
        Interval::point(x)
    }
    #[inline]
    fn powi(self, n: i32) -> Self {
        Interval::powi(self, n)
    }
    #[inline]
    fn sin(self) -> Self {
        Interval::sin(self)
    }
    #[inline]
    fn cos(self) -> Self {
        Interval::cos(self)
    }
    #[inline]
    fn tan(self) -> Self {
        Interval::tan(self)
    }
    #[inline]
    fn exp(self) -> Self {
        Interval::exp(self)
    }
    #[inline]
    fn ln(self) -> Self {
        Interval::ln(self)
    }
    #[inline]
    fn sqrt(self) -> Self {
        Interval::sqrt(self)
    }
    #[inline]
    fn abs(self) -> Self {
        Interval::abs(self)
    }
    #[inline]
    fn min(self, o: Self) -> Self {
        Interval::min(self, o)
    }
    #[inline]
    fn max(self, o: Self) -> Self {
        Interval::max(self, o)
    }
    #[inline]
    fn sign(self) -> Option<bool> {
        if self.lo >= 0.0 {
            Some(true)
        } else if self.hi <= 0.0 {
            Some(false)
        } else {
            None
        }
    }
    #[inline]
    fn hull(self, o: Self) -> Self {
        Interval::hull(self, o)
    }
}

/// A function of one argument.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Function1 {
    Sin,
    Cos,
    Tan,
    Exp,
    Log,
    Sqrt,
    Abs,
}

/// One instruction of the postfix program.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Op {
    Constant(f64),
    Variable(u8),
    Add,
    Sub,
    Mul,
    Div,
    Neg,
    Powi(i32),
    Call(Function1),
    Min,
    Max,
}

/// A parse error: what, and the 1-based column in the expression.
#[derive(Clone, Debug, PartialEq)]
pub struct ExpressionError {
    /// 1-based column (characters) where the problem starts.
    pub column: usize,
    /// What is wrong.
    pub message: String,
}

/// A compiled expression in the variables it was parsed with.
#[derive(Clone, Debug, PartialEq)]
pub struct Expression {
    program: Vec<Op>,
    variables: usize,
}

impl Expression {
    /// Parses `text` with the variables `variables` (at most 8; the
    /// program reads them by position).
    pub fn parse(text: &str, variables: &[&str]) -> Result<Self, ExpressionError> {
        let chars: Vec<char> = text.chars().collect();
        let mut parser = Parser { chars: &chars, pos: 0, variables, program: Vec::new() };
        parser.skip_space();
        if parser.pos == chars.len() {
            return Err(parser.error("the expression is empty"));
        }
        parser.expr()?;
        parser.skip_space();
        if parser.pos < chars.len() {
            return Err(parser.error(format!("unexpected '{}'", chars[parser.pos])));
        }
        let program = parser.program;
        if stack_depth(&program) > MAX_STACK {
            return Err(ExpressionError {
                column: 1,
                message: format!("the expression nests too deeply (more than {MAX_STACK} pending values)"),
            });
        }
        Ok(Self { program, variables: variables.len() })
    }

    /// The value at `vars` (one per declared variable).
    #[inline]
    pub fn eval<T: Number>(&self, vars: &[T]) -> T {
        debug_assert_eq!(vars.len(), self.variables);
        let mut stack = [T::from_f64(0.0); MAX_STACK];
        let mut top = 0;
        for op in &self.program {
            match *op {
                Op::Constant(c) => {
                    stack[top] = T::from_f64(c);
                    top += 1;
                }
                Op::Variable(i) => {
                    stack[top] = vars[i as usize];
                    top += 1;
                }
                Op::Neg => stack[top - 1] = -stack[top - 1],
                Op::Powi(n) => stack[top - 1] = stack[top - 1].powi(n),
                Op::Call(f) => stack[top - 1] = call(f, stack[top - 1]),
                binary => {
                    top -= 1;
                    let (a, b) = (stack[top - 1], stack[top]);
                    stack[top - 1] = match binary {
                        Op::Add => a + b,
                        Op::Sub => a - b,
                        Op::Mul => a * b,
                        Op::Div => a / b,
                        Op::Min => a.min(b),
                        _ => a.max(b),
                    };
                }
            }
        }
        stack[0]
    }
}

#[inline]
fn call<T: Number>(f: Function1, x: T) -> T {
    match f {
        Function1::Sin => x.sin(),
        Function1::Cos => x.cos(),
        Function1::Tan => x.tan(),
        Function1::Exp => x.exp(),
        Function1::Log => x.ln(),
        Function1::Sqrt => x.sqrt(),
        Function1::Abs => x.abs(),
    }
}

/// The largest number of values a program holds at once.
fn stack_depth(program: &[Op]) -> usize {
    let (mut depth, mut max) = (0usize, 0usize);
    for op in program {
        match op {
            Op::Constant(_) | Op::Variable(_) => depth += 1,
            Op::Neg | Op::Powi(_) | Op::Call(_) => {}
            _ => depth -= 1,
        }
        max = max.max(depth);
    }
    max
}

struct Parser<'a> {
    chars: &'a [char],
    pos: usize,
    variables: &'a [&'a str],
    program: Vec<Op>,
}

impl Parser<'_> {
    fn error(&self, message: impl Into<String>) -> ExpressionError {
        ExpressionError { column: self.pos + 1, message: message.into() }
    }

    fn skip_space(&mut self) {
        while self.pos < self.chars.len() && self.chars[self.pos].is_whitespace() {
            self.pos += 1;
        }
    }

    /// The next non-space character, if any.
    fn peek(&mut self) -> Option<char> {
        self.skip_space();
        self.chars.get(self.pos).copied()
    }

    fn expect(&mut self, c: char) -> Result<(), ExpressionError> {
        match self.peek() {
            Some(found) if found == c => {
                self.pos += 1;
                Ok(())
            }
            Some(found) => Err(self.error(format!("expected '{c}', found '{found}'"))),
            None => Err(self.error(format!("expected '{c}' at the end of the expression"))),
        }
    }

    /// Appends `op`, folding it into a constant when its operands are.
    fn emit(&mut self, op: Op) {
        let n = self.program.len();
        let folded = match (op, &self.program[n.saturating_sub(2)..]) {
            (Op::Constant(_) | Op::Variable(_), _) => None,
            (Op::Neg | Op::Powi(_) | Op::Call(_), [.., Op::Constant(a)]) => Some((1, apply(op, *a, 0.0))),
            (_, [Op::Constant(a), Op::Constant(b)]) => Some((2, apply(op, *a, *b))),
            _ => None,
        };
        match folded {
            Some((k, value)) => {
                self.program.truncate(n - k);
                self.program.push(Op::Constant(value));
            }
            None => self.program.push(op),
        }
    }

    fn expr(&mut self) -> Result<(), ExpressionError> {
        self.term()?;
        while let Some(c @ ('+' | '-')) = self.peek() {
            self.pos += 1;
            self.term()?;
            self.emit(if c == '+' { Op::Add } else { Op::Sub });
        }
        Ok(())
    }

    fn term(&mut self) -> Result<(), ExpressionError> {
        self.unary()?;
        while let Some(c @ ('*' | '/')) = self.peek() {
            self.pos += 1;
            self.unary()?;
            self.emit(if c == '*' { Op::Mul } else { Op::Div });
        }
        Ok(())
    }

    fn unary(&mut self) -> Result<(), ExpressionError> {
        match self.peek() {
            Some('-') => {
                self.pos += 1;
                self.unary()?;
                self.emit(Op::Neg);
                Ok(())
            }
            Some('+') => {
                self.pos += 1;
                self.unary()
            }
            _ => self.power(),
        }
    }

    fn power(&mut self) -> Result<(), ExpressionError> {
        self.primary()?;
        if self.peek() == Some('^') {
            self.pos += 1;
            let negative = self.peek() == Some('-');
            if negative {
                self.pos += 1;
            }
            self.skip_space();
            let start = self.pos;
            while self.pos < self.chars.len() && self.chars[self.pos].is_ascii_digit() {
                self.pos += 1;
            }
            let digits: String = self.chars[start..self.pos].iter().collect();
            let next = self.chars.get(self.pos).copied();
            if digits.is_empty() || matches!(next, Some('.' | 'e' | 'E')) {
                self.pos = start;
                return Err(self.error("the exponent of '^' must be an integer literal"));
            }
            let n: i32 = digits.parse().map_err(|_| ExpressionError {
                column: start + 1,
                message: format!("the exponent {digits} is too large"),
            })?;
            self.emit(Op::Powi(if negative { -n } else { n }));
            if self.peek() == Some('^') {
                return Err(self.error("'^' does not chain: write (a^m)^n"));
            }
        }
        Ok(())
    }

    fn primary(&mut self) -> Result<(), ExpressionError> {
        let Some(c) = self.peek() else {
            return Err(self.error("the expression ends where a value is expected"));
        };
        if c.is_ascii_digit() || c == '.' {
            return self.number();
        }
        if c == '(' {
            self.pos += 1;
            self.expr()?;
            return self.expect(')');
        }
        if c.is_alphabetic() || c == '_' {
            return self.name();
        }
        Err(self.error(format!("unexpected '{c}' where a value is expected")))
    }

    fn number(&mut self) -> Result<(), ExpressionError> {
        let start = self.pos;
        let digits = |p: &mut Self| {
            while p.pos < p.chars.len() && p.chars[p.pos].is_ascii_digit() {
                p.pos += 1;
            }
        };
        digits(self);
        if self.chars.get(self.pos) == Some(&'.') {
            self.pos += 1;
            digits(self);
        }
        if matches!(self.chars.get(self.pos), Some('e' | 'E')) {
            let mark = self.pos;
            self.pos += 1;
            if matches!(self.chars.get(self.pos), Some('+' | '-')) {
                self.pos += 1;
            }
            let exponent = self.pos;
            digits(self);
            if self.pos == exponent {
                self.pos = mark;
            }
        }
        let text: String = self.chars[start..self.pos].iter().collect();
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => {
                self.program.push(Op::Constant(v));
                Ok(())
            }
            _ => Err(ExpressionError { column: start + 1, message: format!("'{text}' is not a finite number") }),
        }
    }

    fn name(&mut self) -> Result<(), ExpressionError> {
        let start = self.pos;
        while self.pos < self.chars.len() && (self.chars[self.pos].is_alphanumeric() || self.chars[self.pos] == '_') {
            self.pos += 1;
        }
        let name: String = self.chars[start..self.pos].iter().collect();
        if let Some(i) = self.variables.iter().position(|v| *v == name) {
            self.program.push(Op::Variable(i as u8));
            return Ok(());
        }
        if name == "pi" {
            self.program.push(Op::Constant(std::f64::consts::PI));
            return Ok(());
        }
        let unary = match name.as_str() {
            "sin" => Some(Function1::Sin),
            "cos" => Some(Function1::Cos),
            "tan" => Some(Function1::Tan),
            "exp" => Some(Function1::Exp),
            "log" => Some(Function1::Log),
            "sqrt" => Some(Function1::Sqrt),
            "abs" => Some(Function1::Abs),
            _ => None,
        };
        let binary = match name.as_str() {
            "min" => Some(Op::Min),
            "max" => Some(Op::Max),
            _ => None,
        };
        if unary.is_none() && binary.is_none() {
            let known = self.variables.join(", ");
            return Err(ExpressionError {
                column: start + 1,
                message: format!(
                    "unknown name '{name}' (known: the variables {known}, pi, and sin cos tan exp log sqrt abs min max)"
                ),
            });
        }
        if self.peek() != Some('(') {
            return Err(self.error(format!("the function '{name}' needs its argument in parentheses")));
        }
        self.pos += 1;
        self.expr()?;
        if let Some(op) = binary {
            self.expect(',').map_err(|e| ExpressionError {
                message: format!("{} ('{name}' takes two arguments)", e.message),
                ..e
            })?;
            self.expr()?;
            self.expect(')')?;
            self.emit(op);
        } else if let Some(f) = unary {
            if self.peek() == Some(',') {
                return Err(self.error(format!("'{name}' takes one argument")));
            }
            self.expect(')')?;
            self.emit(Op::Call(f));
        }
        Ok(())
    }
}

/// `op` on constants (b unused for unary ops).
fn apply(op: Op, a: f64, b: f64) -> f64 {
    match op {
        Op::Add => a + b,
        Op::Sub => a - b,
        Op::Mul => a * b,
        Op::Div => a / b,
        Op::Neg => -a,
        Op::Powi(n) => a.powi(n),
        Op::Call(f) => call(f, a),
        Op::Min => a.min(b),
        Op::Max => a.max(b),
        Op::Constant(c) => c,
        Op::Variable(_) => f64::NAN,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::dual::Dual;
    use crate::math::interval::tests::TestRng;

    fn xyz(text: &str) -> Expression {
        Expression::parse(text, &["x", "y", "z"]).unwrap_or_else(|e| panic!("{text}: {e:?}"))
    }

    fn at(text: &str, x: f64, y: f64, z: f64) -> f64 {
        xyz(text).eval(&[x, y, z])
    }

    #[test]
    fn precedence_and_associativity() {
        assert_eq!(at("1 + 2 * 3", 0.0, 0.0, 0.0), 7.0);
        assert_eq!(at("(1 + 2) * 3", 0.0, 0.0, 0.0), 9.0);
        assert_eq!(at("-x^2", 3.0, 0.0, 0.0), -9.0);
        assert_eq!(at("(-x)^2", 3.0, 0.0, 0.0), 9.0);
        assert_eq!(at("8 / 4 / 2", 0.0, 0.0, 0.0), 1.0);
        assert_eq!(at("8 - 4 - 2", 0.0, 0.0, 0.0), 2.0);
        assert_eq!(at("2 * x^3 - y", 2.0, 1.0, 0.0), 15.0);
        assert_eq!(at("x^-2", 2.0, 0.0, 0.0), 0.25);
        assert_eq!(at("--x", 2.0, 0.0, 0.0), 2.0);
        assert_eq!(at("x^2 + y^2 + z^2 - 1", 1.0, 2.0, 3.0), 13.0);
        assert_eq!(at("min(x, y) + max(x, z)", 1.0, 2.0, 3.0), 4.0);
        assert_eq!(at("abs(-x) + sqrt(y) + log(exp(z))", 1.0, 4.0, 3.0), 6.0);
        assert_eq!(at("1.5e1 + .5 + 2E-1", 0.0, 0.0, 0.0), 15.7);
        assert!((at("sin(pi/2) + cos(0) + tan(pi/4)", 0.0, 0.0, 0.0) - 3.0).abs() < 1e-15);
        // Constants are folded: 2·π·3 is one instruction.
        assert_eq!(xyz("2 * pi * 3").program, vec![Op::Constant(6.0 * std::f64::consts::PI)]);
        assert_eq!(xyz("x * (2 + 3)").program.len(), 3);
    }

    #[test]
    fn errors_name_their_column() {
        let cases = [
            ("x^2 + q", 7, "unknown name 'q'"),
            ("x^2 +", 6, "ends where a value is expected"),
            ("(x + 1", 7, "expected ')'"),
            ("x^2.5", 3, "integer literal"),
            ("x^y", 3, "integer literal"),
            ("2 x", 3, "unexpected 'x'"),
            ("x ** 2", 4, "unexpected '*'"),
            ("sin x", 5, "needs its argument in parentheses"),
            ("min(x)", 6, "takes two arguments"),
            ("cos(x, y)", 6, "takes one argument"),
            ("", 1, "empty"),
            ("x # 2", 3, "unexpected '#'"),
            ("x^2^2", 4, "does not chain"),
            ("1e999", 1, "not a finite number"),
        ];
        for (text, column, message) in cases {
            let e = Expression::parse(text, &["x", "y", "z"]).expect_err(text);
            assert_eq!(e.column, column, "{text}: {e:?}");
            assert!(e.message.contains(message), "{text}: {e:?}");
        }
        let e = Expression::parse("u + x", &["u", "v"]).unwrap_err();
        assert_eq!(e.column, 5);
        assert!(e.message.contains("the variables u, v"), "{e:?}");
        let deep = format!("{}x{}", "(1 + ".repeat(40), ")".repeat(40));
        assert!(Expression::parse(&deep, &["x"]).unwrap_err().message.contains("too deeply"));
    }

    const FUNCTIONS: [&str; 5] = [
        "x^2 + y^2 + z^2 - 1",
        "x^4 + y^4 + z^4 - 5*(x^2 + y^2 + z^2) + 11.8",
        "sin(x)*cos(y) + sin(y)*cos(z) + sin(z)*cos(x)",
        "exp(-x*y) - sqrt(abs(z) + 1) / (1 + x^2) + log(2 + tan(0.3*y))",
        "max(abs(x), min(y, z)) - 0.5 + x^-2 * 0.01",
    ];

    /// The inclusion property on whole expressions: f(p) ∈ F(B) for random
    /// boxes B and points p in them.
    #[test]
    fn interval_evaluation_encloses_point_values() {
        let mut rng = TestRng(11);
        for text in FUNCTIONS {
            let f = xyz(text);
            for _ in 0..3000 {
                let mut boxes = [Interval::point(0.0); 3];
                let mut point = [0.0; 3];
                for k in 0..3 {
                    let lo = 4.0 * rng.next_f64() - 2.0;
                    let hi = lo + rng.next_f64().powi(2);
                    boxes[k] = Interval::new(lo, hi);
                    point[k] = lo + (hi - lo) * rng.next_f64();
                }
                let v = f.eval(&point);
                let enclosure = f.eval(&boxes);
                if v.is_finite() {
                    assert!(enclosure.contains(v), "{text} at {point:?}: {v} not in {enclosure:?}");
                }
            }
        }
    }

    /// Dual-number gradients of whole expressions against central
    /// differences.
    #[test]
    fn dual_gradients_match_finite_differences() {
        let mut rng = TestRng(13);
        for text in FUNCTIONS {
            let f = xyz(text);
            for _ in 0..500 {
                let p = [0.3 + rng.next_f64(), 0.2 + rng.next_f64(), rng.next_f64() - 0.5];
                let g = f.eval(&[0, 1, 2].map(|i| Dual::<f64, 3>::variable(p[i], i)));
                for i in 0..3 {
                    let h = 1e-6;
                    let (mut a, mut b) = (p, p);
                    a[i] += h;
                    b[i] -= h;
                    let fd = (f.eval(&a) - f.eval(&b)) / (2.0 * h);
                    assert!((g.d[i] - fd).abs() < 1e-5 * (1.0 + fd.abs()), "{text} ∂{i} at {p:?}: {} vs {fd}", g.d[i]);
                }
                assert_eq!(g.v, f.eval(&p));
            }
        }
    }
}
