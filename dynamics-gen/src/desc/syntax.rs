//! The expression language: a lexer and a recursive-descent parser whose spans are byte
//! offsets into the whole description file.

use super::{Ast, BinOp, DescError, ErrorKind, Func, Span};

/// Deepest nesting of parentheses, calls and signs before the parser gives up.
const MAX_DEPTH: usize = 200;

/// Deepest syntax tree of one expression: a sum or product of `n` terms is `n` levels
/// deep, each nesting adds its own. Every later pass may then recurse on the tree.
pub const MAX_TREE_DEPTH: usize = 1000;

/// Where an expression's text sits in the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Placement {
    /// The text is a verbatim slice of the file starting at this byte offset.
    At(usize),
    /// The text was unescaped from this span of the file: every position maps to all of it.
    Within(Span),
}

impl Placement {
    fn span(self, start: usize, end: usize) -> Span {
        match self {
            Placement::At(base) => Span {
                start: base + start,
                end: base + end,
            },
            Placement::Within(span) => span,
        }
    }
}

/// Parses the expression `src`, found at byte `offset` of `text` (the whole file at `path`).
pub fn parse_expr(path: &str, text: &str, offset: usize, src: &str) -> Result<Ast, DescError> {
    parse_expr_placed(path, text, Placement::At(offset), src)
}

/// Parses the expression `src`, placed in `text` as `place` says.
pub fn parse_expr_placed(
    path: &str,
    text: &str,
    place: Placement,
    src: &str,
) -> Result<Ast, DescError> {
    let fail = |kind, span, message: String, hint: String| {
        DescError::new(kind, path, text, span, message, hint)
    };
    let toks = lex(src, place).map_err(|e| fail(ErrorKind::Syntax, e.span, e.message, e.hint))?;
    let mut parser = Parser {
        toks,
        pos: 0,
        depth: 0,
        tree: 0,
    };
    parser
        .whole()
        .map_err(|e| fail(e.kind, e.span, e.message, e.hint))
}

/// An error before it is located in the file.
struct Failure {
    kind: ErrorKind,
    span: Span,
    message: String,
    hint: String,
}

fn syntax(span: Span, message: String, hint: &str) -> Failure {
    Failure {
        kind: ErrorKind::Syntax,
        span,
        message,
        hint: hint.to_string(),
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(String),
    Ident(String),
    Op(BinOp),
    Minus,
    LParen,
    RParen,
    Comma,
    End,
}

impl Tok {
    fn describe(&self) -> String {
        match self {
            Tok::Num(t) | Tok::Ident(t) => format!("`{t}`"),
            Tok::Op(op) => format!("`{}`", op_char(*op)),
            Tok::Minus => "`-`".into(),
            Tok::LParen => "`(`".into(),
            Tok::RParen => "`)`".into(),
            Tok::Comma => "`,`".into(),
            Tok::End => "the end of the expression".into(),
        }
    }

    fn is_operator(&self) -> bool {
        matches!(self, Tok::Op(_) | Tok::Minus)
    }
}

fn op_char(op: BinOp) -> char {
    match op {
        BinOp::Add => '+',
        BinOp::Sub => '-',
        BinOp::Mul => '*',
        BinOp::Div => '/',
        BinOp::Pow => '^',
    }
}

#[derive(Debug, Clone)]
struct Token {
    tok: Tok,
    span: Span,
}

fn lex(src: &str, place: Placement) -> Result<Vec<Token>, Failure> {
    let bytes = src.as_bytes();
    let mut toks = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        let start = i;
        let tok = match c {
            b' ' | b'\t' | b'\n' | b'\r' => {
                i += 1;
                continue;
            }
            b'0'..=b'9' | b'.' => {
                i = lex_number(src, i, place)?;
                Tok::Num(src[start..i].to_string())
            }
            b'a'..=b'z' | b'A'..=b'Z' | b'_' => {
                while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                    i += 1;
                }
                Tok::Ident(src[start..i].to_string())
            }
            _ => {
                let ch = src[i..].chars().next().unwrap_or('?');
                i += ch.len_utf8();
                single_char_token(ch).ok_or_else(|| unexpected_char(ch, place.span(start, i)))?
            }
        };
        toks.push(Token {
            tok,
            span: place.span(start, i),
        });
    }
    toks.push(Token {
        tok: Tok::End,
        span: place.span(src.len(), src.len()),
    });
    Ok(toks)
}

fn single_char_token(ch: char) -> Option<Tok> {
    Some(match ch {
        '+' => Tok::Op(BinOp::Add),
        '-' => Tok::Minus,
        '*' => Tok::Op(BinOp::Mul),
        '/' => Tok::Op(BinOp::Div),
        '^' => Tok::Op(BinOp::Pow),
        '(' => Tok::LParen,
        ')' => Tok::RParen,
        ',' => Tok::Comma,
        _ => return None,
    })
}

fn unexpected_char(ch: char, span: Span) -> Failure {
    let hint = match ch {
        '[' | ']' | '{' | '}' => "group with parentheses `(` `)` only",
        _ => "expressions use numbers, names, + - * / ^, parentheses and sin cos tan sqrt exp ln",
    };
    syntax(
        span,
        format!("unexpected character `{ch}` in expression"),
        hint,
    )
}

/// Scans a number starting at `start`; returns the end. Digits, an optional fraction and
/// an optional exponent; at least one digit before the exponent.
fn lex_number(src: &str, start: usize, place: Placement) -> Result<usize, Failure> {
    let bytes = src.as_bytes();
    let digits = |mut i: usize| {
        while i < bytes.len() && bytes[i].is_ascii_digit() {
            i += 1;
        }
        i
    };
    let mut i = digits(start);
    let mut mantissa_digits = i - start;
    if i < bytes.len() && bytes[i] == b'.' {
        let frac = digits(i + 1);
        mantissa_digits += frac - i - 1;
        i = frac;
    }
    let malformed = |end: usize| {
        syntax(
            place.span(start, end),
            format!("malformed number `{}`", &src[start..end]),
            "write numbers as `2`, `0.5`, `1.5e-3`",
        )
    };
    if mantissa_digits == 0 {
        return Err(malformed(i));
    }
    if i < bytes.len() && (bytes[i] == b'e' || bytes[i] == b'E') {
        let mut j = i + 1;
        if j < bytes.len() && (bytes[j] == b'+' || bytes[j] == b'-') {
            j += 1;
        }
        let end = digits(j);
        if end == j {
            return Err(malformed(end.max(i + 1)));
        }
        i = end;
    }
    if i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_' || bytes[i] == b'.')
    {
        let mut end = i;
        while end < bytes.len() && (bytes[end].is_ascii_alphanumeric() || bytes[end] == b'_') {
            end += 1;
        }
        return Err(syntax(
            place.span(start, end.max(i + 1)),
            format!("malformed number `{}`", &src[start..end.max(i + 1)]),
            "write products explicitly, as in `2 * x`",
        ));
    }
    Ok(i)
}

struct Parser {
    toks: Vec<Token>,
    pos: usize,
    depth: usize,
    /// Depth of the tree the last parsing function returned.
    tree: usize,
}

fn join(a: Span, b: Span) -> Span {
    Span {
        start: a.start.min(b.start),
        end: a.end.max(b.end),
    }
}

fn with_span(ast: Ast, new: Span) -> Ast {
    match ast {
        Ast::Num { text, .. } => Ast::Num { text, span: new },
        Ast::Ident { name, .. } => Ast::Ident { name, span: new },
        Ast::Neg { arg, .. } => Ast::Neg { arg, span: new },
        Ast::Binary { op, lhs, rhs, .. } => Ast::Binary {
            op,
            lhs,
            rhs,
            span: new,
        },
        Ast::Call { func, arg, .. } => Ast::Call {
            func,
            arg,
            span: new,
        },
    }
}

fn binary(op: BinOp, lhs: Ast, rhs: Ast) -> Ast {
    let span = join(lhs.span(), rhs.span());
    Ast::Binary {
        op,
        lhs: Box::new(lhs),
        rhs: Box::new(rhs),
        span,
    }
}

impl Parser {
    fn peek(&self) -> &Token {
        &self.toks[self.pos]
    }

    fn bump(&mut self) -> Token {
        let t = self.toks[self.pos].clone();
        if t.tok != Tok::End {
            self.pos += 1;
        }
        t
    }

    /// The whole input: one expression and nothing after it.
    fn whole(&mut self) -> Result<Ast, Failure> {
        if self.peek().tok == Tok::End {
            return Err(syntax(
                self.peek().span,
                "empty expression".into(),
                "write an expression, for example `0` or `m * g * l`",
            ));
        }
        let ast = self.sum()?;
        let next = self.peek().clone();
        match next.tok {
            Tok::End => Ok(ast),
            Tok::RParen => Err(syntax(
                next.span,
                "unmatched `)`".into(),
                "remove it or add the matching `(`",
            )),
            Tok::Comma => Err(syntax(
                next.span,
                "unexpected `,` outside a function call".into(),
                "an expression is a single value; functions take one argument",
            )),
            _ => Err(syntax(
                next.span,
                format!("expected an operator before {}", next.tok.describe()),
                "write products explicitly, as in `2 * x`",
            )),
        }
    }

    fn enter(&mut self, at: Span) -> Result<(), Failure> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(syntax(
                at,
                "expression nested too deeply".into(),
                "split it into lumped parameters",
            ));
        }
        Ok(())
    }

    /// The depth of a node over children of depths `kids`; past [`MAX_TREE_DEPTH`] an error
    /// at `at`.
    fn grow(&mut self, kids: usize, at: Span) -> Result<(), Failure> {
        self.tree = kids + 1;
        if self.tree > MAX_TREE_DEPTH {
            return Err(Failure {
                kind: ErrorKind::TooLarge,
                span: at,
                message: format!(
                    "expression too large: its syntax tree is deeper than {MAX_TREE_DEPTH} levels here (a sum or product of n terms is n levels deep)"
                ),
                hint: "group the terms in parentheses, or split the expression into lumped parameters".into(),
            });
        }
        Ok(())
    }

    fn sum(&mut self) -> Result<Ast, Failure> {
        let mut lhs = self.product()?;
        loop {
            let op = match self.peek().tok {
                Tok::Op(BinOp::Add) => BinOp::Add,
                Tok::Minus => BinOp::Sub,
                _ => return Ok(lhs),
            };
            let at = self.bump().span;
            let dl = self.tree;
            let rhs = self.product()?;
            self.grow(dl.max(self.tree), at)?;
            lhs = binary(op, lhs, rhs);
        }
    }

    fn product(&mut self) -> Result<Ast, Failure> {
        let mut lhs = self.unary()?;
        while let Tok::Op(op @ (BinOp::Mul | BinOp::Div)) = self.peek().tok {
            let at = self.bump().span;
            let dl = self.tree;
            let rhs = self.unary()?;
            self.grow(dl.max(self.tree), at)?;
            lhs = binary(op, lhs, rhs);
        }
        Ok(lhs)
    }

    /// A signed power: `-` binds looser than `^` and tighter than `*`.
    fn unary(&mut self) -> Result<Ast, Failure> {
        if self.peek().tok != Tok::Minus {
            return self.power();
        }
        let minus = self.bump();
        self.enter(minus.span)?;
        let arg = self.unary()?;
        self.depth -= 1;
        self.grow(self.tree, minus.span)?;
        Ok(Ast::Neg {
            span: join(minus.span, arg.span()),
            arg: Box::new(arg),
        })
    }

    /// `atom ^ exponent`, right-associative; the exponent may carry a sign (`x^-2`).
    fn power(&mut self) -> Result<Ast, Failure> {
        let base = self.atom()?;
        if self.peek().tok != Tok::Op(BinOp::Pow) {
            return Ok(base);
        }
        let caret = self.bump();
        let db = self.tree;
        self.enter(caret.span)?;
        let exp = self.unary()?;
        self.depth -= 1;
        self.grow(db.max(self.tree), caret.span)?;
        Ok(binary(BinOp::Pow, base, exp))
    }

    fn atom(&mut self) -> Result<Ast, Failure> {
        let t = self.bump();
        self.tree = 1;
        match t.tok {
            Tok::Num(text) => Ok(Ast::Num { text, span: t.span }),
            Tok::Ident(name) if self.peek().tok == Tok::LParen => self.call(name, t.span),
            Tok::Ident(name) => match Func::from_name(&name) {
                Some(_) => Err(syntax(
                    t.span,
                    format!("function `{name}` used without an argument"),
                    "write the argument in parentheses, as in `sin(x)`",
                )),
                None => Ok(Ast::Ident { name, span: t.span }),
            },
            Tok::LParen => self.group(t.span),
            Tok::End => Err(self.missing_operand(t)),
            _ => Err(syntax(
                t.span,
                format!(
                    "expected a number, a name or `(`, found {}",
                    t.tok.describe()
                ),
                "every operator needs an operand on each side",
            )),
        }
    }

    fn missing_operand(&self, end: Token) -> Failure {
        let prev = &self.toks[self.pos.saturating_sub(1)];
        if prev.tok.is_operator() {
            syntax(
                prev.span,
                format!("{} is missing its right operand", prev.tok.describe()),
                "complete the expression or remove the trailing operator",
            )
        } else {
            syntax(
                end.span,
                "unexpected end of expression".into(),
                "complete the expression",
            )
        }
    }

    /// A parenthesized expression; its span includes the parentheses.
    fn group(&mut self, open: Span) -> Result<Ast, Failure> {
        self.enter(open)?;
        let inner = self.sum()?;
        self.depth -= 1;
        let close = self.expect_close(open)?;
        Ok(with_span(inner, join(open, close)))
    }

    fn expect_close(&mut self, open: Span) -> Result<Span, Failure> {
        let t = self.peek().clone();
        match t.tok {
            Tok::RParen => Ok(self.bump().span),
            Tok::End => Err(syntax(
                open,
                "unclosed parenthesis".into(),
                "add the matching `)`",
            )),
            _ => Err(syntax(
                t.span,
                format!("expected `)` or an operator, found {}", t.tok.describe()),
                "write products explicitly, as in `2 * x`",
            )),
        }
    }

    /// `name(args)`: the name must be a function and take exactly one argument.
    fn call(&mut self, name: String, name_span: Span) -> Result<Ast, Failure> {
        let func = Func::from_name(&name).ok_or_else(|| unknown_function(&name, name_span))?;
        let open = self.bump().span;
        self.enter(open)?;
        let mut args = Vec::new();
        if self.peek().tok != Tok::RParen {
            args.push(self.sum()?);
            while self.peek().tok == Tok::Comma {
                self.bump();
                args.push(self.sum()?);
            }
        }
        self.depth -= 1;
        let close = self.expect_close(open)?;
        let span = join(name_span, close);
        self.grow(self.tree, span)?;
        if args.len() != 1 {
            return Err(syntax(
                span,
                format!(
                    "function `{name}` takes exactly one argument, found {}",
                    args.len()
                ),
                "all functions of the language take one argument, as in `sin(x)`",
            ));
        }
        Ok(Ast::Call {
            func,
            arg: Box::new(args.remove(0)),
            span,
        })
    }
}

const FUNCS: [Func; 6] = [
    Func::Sin,
    Func::Cos,
    Func::Tan,
    Func::Sqrt,
    Func::Exp,
    Func::Ln,
];

fn unknown_function(name: &str, span: Span) -> Failure {
    let known: Vec<&str> = FUNCS.iter().map(|f| f.name()).collect();
    let close = FUNCS
        .iter()
        .map(|f| f.name())
        .filter(|f| name.starts_with(f) || super::parse::edit_distance(name, f) <= 1)
        .max_by_key(|f| f.len());
    let hint = match close {
        Some(f) => format!("did you mean `{f}`?"),
        None => "for a product with a parenthesized factor write `*` explicitly".into(),
    };
    Failure {
        kind: ErrorKind::UnknownFunction,
        span,
        message: format!(
            "unknown function `{name}`; the functions are {}",
            known.join(", ")
        ),
        hint,
    }
}
