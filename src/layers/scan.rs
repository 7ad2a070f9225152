//! The lexer and scanner of the layer checks: what one file declares
//! (`mod x;`, inline modules) and every module path it writes (`use` trees
//! and paths in code), with comments, strings, character literals and
//! `#[cfg(test)]` items left out (see [`super`] for how they are resolved).

use std::collections::BTreeSet;

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Ident(String),
    /// `::`
    Sep,
    Punct(char),
}

#[derive(Debug, Clone)]
struct Token {
    tok: Tok,
    line: usize,
}

impl Token {
    fn is(&self, c: char) -> bool {
        self.tok == Tok::Punct(c)
    }
    fn ident(&self) -> Option<&str> {
        match &self.tok {
            Tok::Ident(s) => Some(s),
            _ => None,
        }
    }
}

/// The index past a string whose opening quote is at `open` (`raw`: no
/// escapes, closed by a quote and `hashes` `#`s).
fn skip_string(c: &[char], open: usize, raw: bool, hashes: usize, line: &mut usize) -> usize {
    let mut j = open + 1;
    while j < c.len() {
        match c[j] {
            '\\' if !raw => {
                if c.get(j + 1) == Some(&'\n') {
                    *line += 1;
                }
                j += 2;
            }
            '"' if c[j + 1..]
                .iter()
                .take(hashes)
                .filter(|&&h| h == '#')
                .count()
                == hashes =>
            {
                return j + 1 + hashes;
            }
            ch => {
                if ch == '\n' {
                    *line += 1;
                }
                j += 1;
            }
        }
    }
    j
}

/// Identifiers, `::` and single punctuation of Rust source, with their lines;
/// comments, strings, character literals and numbers are dropped.
fn lex(src: &str) -> Vec<Token> {
    let c: Vec<char> = src.chars().collect();
    let (n, mut i, mut line) = (c.len(), 0, 1);
    let mut out = Vec::new();
    let at = |k: usize| c.get(k).copied().unwrap_or(' ');
    while i < n {
        let ch = c[i];
        if ch == '\n' {
            line += 1;
            i += 1;
        } else if ch.is_whitespace() {
            i += 1;
        } else if ch == '/' && at(i + 1) == '/' {
            while i < n && c[i] != '\n' {
                i += 1;
            }
        } else if ch == '/' && at(i + 1) == '*' {
            let mut depth = 0;
            while i < n {
                if c[i] == '/' && at(i + 1) == '*' {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && at(i + 1) == '/' {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    line += usize::from(c[i] == '\n');
                    i += 1;
                }
            }
        } else if ch == '"' {
            i = skip_string(&c, i, false, 0, &mut line);
        } else if ch == '\'' {
            // A character literal, else a lifetime or a label.
            if at(i + 1) == '\\' {
                let mut j = i + 3;
                while j < n && c[j] != '\'' {
                    j += 1;
                }
                i = j + 1;
            } else if at(i + 2) == '\'' {
                i += 3;
            } else {
                out.push(Token {
                    tok: Tok::Punct('\''),
                    line,
                });
                i += 1;
            }
        } else if ch.is_ascii_alphabetic() || ch == '_' {
            let start = i;
            while i < n && (c[i].is_ascii_alphanumeric() || c[i] == '_') {
                i += 1;
            }
            let word: String = c[start..i].iter().collect();
            let w = word.as_str();
            if matches!(w, "r" | "br" | "cr") && (at(i) == '"' || at(i) == '#') {
                let mut j = i;
                while at(j) == '#' {
                    j += 1;
                }
                if at(j) == '"' {
                    i = skip_string(&c, j, true, j - i, &mut line);
                } else {
                    i = j; // a raw identifier, `r#name`: read on as `name`
                }
            } else if matches!(w, "b" | "c") && at(i) == '"' {
                i = skip_string(&c, i, false, 0, &mut line);
            } else if !(w == "b" && at(i) == '\'') {
                out.push(Token {
                    tok: Tok::Ident(word),
                    line,
                });
            }
        } else if ch.is_ascii_digit() {
            while i < n
                && (c[i].is_ascii_alphanumeric()
                    || c[i] == '_'
                    || (c[i] == '.' && at(i + 1).is_ascii_digit()))
            {
                i += 1;
            }
        } else if ch == ':' && at(i + 1) == ':' {
            out.push(Token {
                tok: Tok::Sep,
                line,
            });
            i += 2;
        } else {
            out.push(Token {
                tok: Tok::Punct(ch),
                line,
            });
            i += 1;
        }
    }
    out
}

/// The index past the item that starts at `j`: its `;`, or the `}` that
/// closes its first brace.
fn item_end(t: &[Token], j: usize) -> usize {
    let mut depth = 0i32;
    for (k, tok) in t.iter().enumerate().skip(j) {
        match tok.tok {
            Tok::Punct('(' | '[' | '{') => depth += 1,
            Tok::Punct(')' | ']') => depth -= 1,
            Tok::Punct('}') => {
                depth -= 1;
                if depth == 0 {
                    return k + 1;
                }
            }
            Tok::Punct(';') if depth == 0 => return k + 1,
            _ => {}
        }
    }
    t.len()
}

/// The tokens of one file without its `#[cfg(test)]` items, and the child
/// modules declared under `#[cfg(test)]`.
fn without_tests(t: Vec<Token>) -> (Vec<Token>, BTreeSet<String>) {
    let attr = ["#", "[", "cfg", "(", "test", ")", "]"];
    let is_attr = |i: usize| {
        attr.iter().enumerate().all(|(k, a)| {
            t.get(i + k).is_some_and(|x| match &x.tok {
                Tok::Ident(s) => s == a,
                Tok::Punct(c) => a.len() == 1 && a.starts_with(*c),
                Tok::Sep => false,
            })
        })
    };
    let (mut keep, mut tests, mut i) = (Vec::new(), BTreeSet::new(), 0);
    while i < t.len() {
        if !is_attr(i) {
            keep.push(t[i].clone());
            i += 1;
            continue;
        }
        let end = item_end(&t, i + attr.len());
        let item: Vec<&str> = t[i + attr.len()..end]
            .iter()
            .filter_map(Token::ident)
            .collect();
        if let Some(k) = item.iter().position(|w| *w == "mod") {
            if t[end - 1].is(';') {
                tests.insert(item[k + 1].to_string());
            }
        }
        i = end;
    }
    (keep, tests)
}

/// One `use` leaf or one path in code: its segments, the name it binds
/// (`use` only), its line and how many inline modules enclose it.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Use {
    pub(super) segs: Vec<String>,
    pub(super) alias: Option<String>,
    pub(super) line: usize,
    pub(super) inline: usize,
    pub(super) is_use: bool,
}

/// Parses the use tree at `t[*k]`, appending its leaves under `prefix`.
fn use_tree(
    t: &[Token],
    k: &mut usize,
    prefix: Vec<String>,
    out: &mut Vec<(Vec<String>, Option<String>)>,
) {
    let mut segs = prefix;
    while let Some(tok) = t.get(*k) {
        match &tok.tok {
            Tok::Ident(s) => {
                segs.push(s.clone());
                *k += 1;
                if t.get(*k).is_some_and(|x| x.tok == Tok::Sep) {
                    *k += 1;
                    continue;
                }
                let mut alias = None;
                if t.get(*k).and_then(Token::ident) == Some("as") {
                    alias = t.get(*k + 1).and_then(Token::ident).map(str::to_string);
                    *k += 2;
                }
                if segs.last().map(String::as_str) == Some("self") {
                    segs.pop();
                }
                let alias = alias.or_else(|| segs.last().cloned()).filter(|a| a != "_");
                out.push((segs, alias));
                return;
            }
            Tok::Punct('{') => {
                *k += 1;
                while t.get(*k).is_some_and(|x| !x.is('}')) {
                    let at = *k;
                    use_tree(t, k, segs.clone(), out);
                    if t.get(*k).is_some_and(|x| x.is(',')) || *k == at {
                        *k += 1;
                    }
                }
                *k += 1;
                return;
            }
            Tok::Punct('*') => {
                *k += 1;
                out.push((segs, None));
                return;
            }
            _ => return, // `use ::extern_crate…`
        }
    }
}

/// What one file declares and uses.
#[derive(Debug, Default)]
pub(super) struct Scan {
    /// Child modules declared `mod x;`: name and whether it is public.
    pub(super) children: Vec<(String, bool)>,
    /// Child modules declared under `#[cfg(test)]`.
    pub(super) test_children: BTreeSet<String>,
    /// Names of inline modules (part of the file).
    pub(super) inline_mods: BTreeSet<String>,
    pub(super) uses: Vec<Use>,
}

pub(super) fn scan(src: &str) -> Scan {
    let (t, test_children) = without_tests(lex(src));
    let mut s = Scan {
        test_children,
        ..Scan::default()
    };
    let (mut stack, mut next_is_mod, mut k) = (Vec::<bool>::new(), false, 0);
    let depth = |stack: &[bool]| stack.iter().filter(|&&m| m).count();
    while k < t.len() {
        let prev_sep = k > 0 && t[k - 1].tok == Tok::Sep;
        match &t[k].tok {
            Tok::Punct('{') => stack.push(std::mem::take(&mut next_is_mod)),
            Tok::Punct('}') => {
                stack.pop();
            }
            Tok::Ident(w) if w == "mod" => {
                if let (Some(name), Some(after)) =
                    (t.get(k + 1).and_then(Token::ident), t.get(k + 2))
                {
                    if after.is(';') && depth(&stack) == 0 {
                        let public = k > 0 && (t[k - 1].ident() == Some("pub") || t[k - 1].is(')'));
                        s.children.push((name.to_string(), public));
                    } else if after.is('{') {
                        s.inline_mods.insert(name.to_string());
                        next_is_mod = true;
                    }
                }
            }
            Tok::Ident(w) if w == "use" => {
                let mut leaves = Vec::new();
                let mut j = k + 1;
                use_tree(&t, &mut j, Vec::new(), &mut leaves);
                for (segs, alias) in leaves {
                    s.uses.push(Use {
                        segs,
                        alias,
                        line: t[k].line,
                        inline: depth(&stack),
                        is_use: true,
                    });
                }
                k = j;
                continue;
            }
            Tok::Ident(first) if !prev_sep && t.get(k + 1).is_some_and(|x| x.tok == Tok::Sep) => {
                let mut segs = vec![first.clone()];
                let mut j = k + 1;
                while t.get(j).is_some_and(|x| x.tok == Tok::Sep) {
                    match t.get(j + 1).and_then(Token::ident) {
                        Some(w) => segs.push(w.to_string()),
                        None => break,
                    }
                    j += 2;
                }
                s.uses.push(Use {
                    segs,
                    alias: None,
                    line: t[k].line,
                    inline: depth(&stack),
                    is_use: false,
                });
                k = j;
                continue;
            }
            _ => {}
        }
        k += 1;
    }
    s
}

#[test]
fn comments_strings_and_tests_do_not_count() {
    let src = r##"
        // use crate::a;
        /* crate::b /* nested */ crate::c */
        /// [`crate::d`]
        let s = "crate::e \" crate::f"; let r = r#"crate::g "# ; let b = b"crate::h";
        let c = '"'; let q = '\''; fn f<'a>(x: &'a str) {} let e = '\u{1F600}';
        #[cfg(test)]
        mod tests { use crate::i; }
        #[cfg(test)]
        mod more;
        crate::j::k();
    "##;
    let s = scan(src);
    let found: Vec<&[String]> = s.uses.iter().map(|u| u.segs.as_slice()).collect();
    assert_eq!(found, [["crate".to_string(), "j".into(), "k".into()]]);
    assert_eq!(s.test_children, BTreeSet::from(["more".to_string()]));
}

#[test]
fn use_trees_and_paths_are_read_whole() {
    let s = scan(
        "pub(crate) use crate::{a, b::{self, c as d}, e::*};\nmod avx { use super::x; }\npub mod y;\nfn g() { super::super::z::w(); Self::new(); }",
    );
    let uses: Vec<(String, Option<String>, usize)> = s
        .uses
        .iter()
        .map(|u| (u.segs.join("::"), u.alias.clone(), u.inline))
        .collect();
    let own = |a: &str| Some(a.to_string());
    assert_eq!(
        uses,
        [
            ("crate::a".to_string(), own("a"), 0),
            ("crate::b".into(), own("b"), 0),
            ("crate::b::c".into(), own("d"), 0),
            ("crate::e".into(), None, 0),
            ("super::x".into(), own("x"), 1),
            ("super::super::z::w".into(), None, 0),
            ("Self::new".into(), None, 0),
        ]
    );
    assert_eq!(s.children, [("y".to_string(), true)]);
    assert_eq!(s.inline_mods, BTreeSet::from(["avx".to_string()]));
}
