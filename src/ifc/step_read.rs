//! A small ISO 10303-21 (STEP physical file) reader: the counterpart of [`super::step`].
//!
//! [`parse`] reads a whole exchange structure and returns the DATA section's instances with their
//! attribute values, each remembering the line it starts on; every syntax error carries the 1-based line
//! and a reason. What it understands is the encoding of ISO 10303-21 (2nd edition) that simple entity
//! instances use: strings with `''`, `\\`, `\S\`, `\X\hh`, `\X2\…\X0\` and `\X4\…\X0\` escapes (line
//! breaks inside a string are not part of it), integers, reals, enums and booleans `.X.`, `$`, `*`,
//! binaries `"…"`, nested lists, typed values `IFCLABEL('x')`, references `#n`, and `/* */` comments.
//! Complex (multi-leaf) instances `#n=(A()B());` are reported as errors: asbuilt never writes them.

use std::collections::HashMap;

/// One attribute value.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// `$`: not set.
    Null,
    /// `*`: derived in a subtype.
    Derived,
    /// An integer, written without a '.'.
    Integer(i64),
    /// A real, written with a '.'.
    Real(f64),
    /// A string with its escapes decoded.
    String(String),
    /// `.NAME.` without the dots (booleans are `T` / `F`).
    Enum(String),
    /// `"…"`: hex digits as written.
    Binary(String),
    /// `#n`.
    Ref(u32),
    /// `( … )`: an aggregate (list, set or array).
    List(Vec<Value>),
    /// A select value written with its type: `IFCLABEL('x')`.
    Typed(String, Box<Value>),
}

impl Value {
    /// The number of an integer or real.
    pub fn number(&self) -> Option<f64> {
        match self {
            Value::Real(x) => Some(*x),
            Value::Integer(i) => Some(*i as f64),
            _ => None,
        }
    }
    /// The instance id of a reference `#n`.
    pub fn reference(&self) -> Option<u32> {
        if let Value::Ref(r) = self { Some(*r) } else { None }
    }
    /// The items of a list.
    pub fn list(&self) -> Option<&[Value]> {
        if let Value::List(v) = self { Some(v) } else { None }
    }
    /// The text of a string, also inside a typed value.
    pub fn text(&self) -> Option<&str> {
        match self {
            Value::String(s) => Some(s),
            Value::Typed(_, v) => v.text(),
            _ => None,
        }
    }
}

/// One entity instance of the DATA section.
#[derive(Debug, Clone, PartialEq)]
pub struct Instance {
    /// The instance id `n` of `#n=`.
    pub id: u32,
    /// Upper case entity name (`IFCBEAM`).
    pub keyword: String,
    /// The attribute values, in schema order.
    pub attributes: Vec<Value>,
    /// 1-based line of the `#n=`.
    pub line: u64,
}

/// A syntax error: where and why.
#[derive(Debug, Clone, PartialEq)]
pub struct ParseError {
    /// The 1-based line of the error.
    pub line: u64,
    /// What is wrong there.
    pub reason: String,
}

impl std::fmt::Display for ParseError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "line {}: {}", self.line, self.reason)
    }
}

/// The DATA section, by instance id.
#[derive(Debug, Clone, Default)]
pub struct Data {
    /// Every instance, by its id.
    pub instances: HashMap<u32, Instance>,
}

impl Data {
    /// The instance `#id`, if there is one.
    pub fn get(&self, id: u32) -> Option<&Instance> {
        self.instances.get(&id)
    }
}

type R<T> = std::result::Result<T, ParseError>;

/// Parses a whole exchange structure: header checked for shape, DATA instances returned.
pub fn parse(text: &str) -> R<Data> {
    let mut p = Parser { s: text.as_bytes(), pos: 0, line: 1 };
    p.expect_keyword("ISO-10303-21")?;
    p.expect(b';')?;
    p.expect_keyword("HEADER")?;
    p.expect(b';')?;
    while !p.peek_keyword("ENDSEC")? {
        p.keyword()?;
        p.arguments()?;
        p.expect(b';')?;
    }
    p.expect_keyword("ENDSEC")?;
    p.expect(b';')?;
    let mut data = Data::default();
    while p.peek_keyword("DATA")? {
        p.keyword()?;
        if p.peek()? == Some(b'(') {
            p.arguments()?;
        }
        p.expect(b';')?;
        while !p.peek_keyword("ENDSEC")? {
            let inst = p.instance()?;
            let line = inst.line;
            if let Some(prev) = data.instances.insert(inst.id, inst) {
                return Err(ParseError {
                    line,
                    reason: format!("#{} is defined twice (first on line {})", prev.id, prev.line),
                });
            }
        }
        p.expect_keyword("ENDSEC")?;
        p.expect(b';')?;
    }
    p.expect_keyword("END-ISO-10303-21")?;
    p.expect(b';')?;
    if p.peek()?.is_some() {
        return p.fail("text after END-ISO-10303-21;");
    }
    Ok(data)
}

struct Parser<'a> {
    s: &'a [u8],
    pos: usize,
    line: u64,
}

impl Parser<'_> {
    fn fail<T>(&self, reason: impl Into<String>) -> R<T> {
        Err(ParseError { line: self.line, reason: reason.into() })
    }

    /// Skips white space and comments; the next byte, if any.
    fn peek(&mut self) -> R<Option<u8>> {
        loop {
            match self.s.get(self.pos) {
                Some(b'\n') => {
                    self.line += 1;
                    self.pos += 1;
                }
                Some(b' ' | b'\t' | b'\r') => self.pos += 1,
                Some(b'/') if self.s.get(self.pos + 1) == Some(&b'*') => {
                    let start = self.line;
                    self.pos += 2;
                    loop {
                        match self.s.get(self.pos) {
                            None => {
                                return Err(ParseError { line: start, reason: "comment not closed with */".into() });
                            }
                            Some(b'*') if self.s.get(self.pos + 1) == Some(&b'/') => {
                                self.pos += 2;
                                break;
                            }
                            Some(b'\n') => self.line += 1,
                            _ => {}
                        }
                        self.pos += 1;
                    }
                }
                other => return Ok(other.copied()),
            }
        }
    }

    /// Moves past the bytes that satisfy `keep`; where they started.
    fn skip(&mut self, keep: impl Fn(u8) -> bool) -> usize {
        let start = self.pos;
        while self.s.get(self.pos).is_some_and(|&c| keep(c)) {
            self.pos += 1;
        }
        start
    }

    fn describe(b: Option<u8>) -> String {
        match b {
            None => "the end of the file".into(),
            Some(c) if c.is_ascii_graphic() => format!("'{}'", c as char),
            Some(c) => format!("byte 0x{c:02X}"),
        }
    }

    fn expect(&mut self, c: u8) -> R<()> {
        let got = self.peek()?;
        if got == Some(c) {
            self.pos += 1;
            return Ok(());
        }
        self.fail(format!("expected '{}', found {}", c as char, Self::describe(got)))
    }

    /// A keyword (entity or section name, standard or user-defined `!NAME`), upper-cased.
    fn keyword(&mut self) -> R<String> {
        let got = self.peek()?;
        if !got.is_some_and(|c| c.is_ascii_alphabetic() || c == b'_' || c == b'!') {
            return self.fail(format!("expected a keyword, found {}", Self::describe(got)));
        }
        let start = self.pos;
        self.pos += 1;
        self.skip(|c| c.is_ascii_alphanumeric() || c == b'_' || c == b'-');
        Ok(String::from_utf8_lossy(&self.s[start..self.pos]).to_ascii_uppercase())
    }

    fn peek_keyword(&mut self, k: &str) -> R<bool> {
        self.peek()?;
        let end = self.pos + k.len();
        let same = self.s.get(self.pos..end).is_some_and(|w| w.eq_ignore_ascii_case(k.as_bytes()));
        let boundary = !self.s.get(end).is_some_and(|c| c.is_ascii_alphanumeric() || *c == b'_' || *c == b'-');
        Ok(same && boundary)
    }

    fn expect_keyword(&mut self, k: &str) -> R<()> {
        if self.peek_keyword(k)? {
            self.pos += k.len();
            return Ok(());
        }
        let got = self.peek()?;
        self.fail(format!("expected {k}, found {}", Self::describe(got)))
    }

    /// `#n=KEYWORD(…);`
    fn instance(&mut self) -> R<Instance> {
        self.expect(b'#')?;
        let line = self.line;
        let id = self.digits()?;
        let id: u32 = id.parse().or_else(|_| self.fail(format!("instance name #{id} is out of range")))?;
        self.expect(b'=')?;
        if self.peek()? == Some(b'(') {
            return self.fail(format!("#{id}: complex entity instances are not supported"));
        }
        let keyword = self.keyword()?;
        let attributes = self.arguments()?;
        self.expect(b';')?;
        Ok(Instance { id, keyword, attributes, line })
    }

    fn digits(&mut self) -> R<String> {
        let start = self.skip(|c| c.is_ascii_digit());
        if start == self.pos {
            return self.fail(format!("expected digits, found {}", Self::describe(self.s.get(self.pos).copied())));
        }
        Ok(String::from_utf8_lossy(&self.s[start..self.pos]).into_owned())
    }

    /// `(v, v, …)`
    fn arguments(&mut self) -> R<Vec<Value>> {
        self.expect(b'(')?;
        let mut out = Vec::new();
        if self.peek()? == Some(b')') {
            self.pos += 1;
            return Ok(out);
        }
        loop {
            out.push(self.value()?);
            match self.peek()? {
                Some(b',') => self.pos += 1,
                Some(b')') => {
                    self.pos += 1;
                    return Ok(out);
                }
                got => return self.fail(format!("expected ',' or ')' in a list, found {}", Self::describe(got))),
            }
        }
    }

    fn value(&mut self) -> R<Value> {
        match self.peek()? {
            Some(b'$') => {
                self.pos += 1;
                Ok(Value::Null)
            }
            Some(b'*') => {
                self.pos += 1;
                Ok(Value::Derived)
            }
            Some(b'#') => {
                self.pos += 1;
                let d = self.digits()?;
                d.parse().map(Value::Ref).or_else(|_| self.fail(format!("reference #{d} is out of range")))
            }
            Some(b'.') => self.enumeration(),
            Some(b'\'') => self.string().map(Value::String),
            Some(b'"') => self.binary(),
            Some(b'(') => self.arguments().map(Value::List),
            Some(c) if c == b'+' || c == b'-' || c.is_ascii_digit() => self.number(),
            Some(c) if c.is_ascii_alphabetic() || c == b'_' || c == b'!' => {
                let k = self.keyword()?;
                let mut args = self.arguments()?;
                if args.len() != 1 {
                    return self.fail(format!("typed value {k}(…) must hold exactly one value, has {}", args.len()));
                }
                Ok(Value::Typed(k, Box::new(args.remove(0))))
            }
            got => self.fail(format!("expected a value, found {}", Self::describe(got))),
        }
    }

    fn enumeration(&mut self) -> R<Value> {
        self.pos += 1;
        let start = self.skip(|c| c.is_ascii_alphanumeric() || c == b'_');
        if start == self.pos || self.s.get(self.pos) != Some(&b'.') {
            return self.fail("an enumeration value must look like .NAME.");
        }
        let name = String::from_utf8_lossy(&self.s[start..self.pos]).to_ascii_uppercase();
        self.pos += 1;
        Ok(Value::Enum(name))
    }

    fn number(&mut self) -> R<Value> {
        let start = self.pos;
        let at = |p: &Self, i: usize| p.s.get(i).copied();
        if matches!(at(self, self.pos), Some(b'+' | b'-')) {
            self.pos += 1;
        }
        self.digits()?;
        let mut real = false;
        if at(self, self.pos) == Some(b'.') {
            real = true;
            self.pos += 1;
            self.skip(|c| c.is_ascii_digit());
            if matches!(at(self, self.pos), Some(b'E' | b'e')) {
                self.pos += 1;
                if matches!(at(self, self.pos), Some(b'+' | b'-')) {
                    self.pos += 1;
                }
                self.digits()?;
            }
        }
        let text = std::str::from_utf8(&self.s[start..self.pos]).unwrap_or_default();
        if real {
            // Rust does not read "1." or "1.E5": put a zero after a dot that has no digit behind it.
            let fixed = match text.split_once('.') {
                Some((a, b)) if !b.starts_with(|c: char| c.is_ascii_digit()) => format!("{a}.0{b}"),
                _ => text.to_string(),
            };
            fixed.parse().map(Value::Real).or_else(|_| self.fail(format!("'{text}' is not a real number")))
        } else {
            text.parse().map(Value::Integer).or_else(|_| self.fail(format!("integer '{text}' is out of range")))
        }
    }

    fn binary(&mut self) -> R<Value> {
        self.pos += 1;
        let start = self.skip(|c| c.is_ascii_hexdigit());
        if self.s.get(self.pos) != Some(&b'"') {
            return self.fail("a binary value holds hex digits between double quotes");
        }
        let hex = String::from_utf8_lossy(&self.s[start..self.pos]).into_owned();
        self.pos += 1;
        Ok(Value::Binary(hex))
    }

    /// A string literal, escapes decoded.
    fn string(&mut self) -> R<String> {
        let start_line = self.line;
        self.pos += 1;
        let mut out = String::new();
        loop {
            let Some(&c) = self.s.get(self.pos) else {
                return Err(ParseError { line: start_line, reason: "string not closed with '".into() });
            };
            self.pos += 1;
            match c {
                b'\'' if self.s.get(self.pos) == Some(&b'\'') => {
                    self.pos += 1;
                    out.push('\'');
                }
                b'\'' => return Ok(out),
                b'\\' => self.escape(&mut out)?,
                b'\n' => self.line += 1,
                b'\r' => {}
                c if c.is_ascii() => out.push(c as char),
                _ => {
                    // Raw UTF-8 (not allowed by the standard, written by some tools): keep it whole.
                    let begin = self.pos - 1;
                    let len = match c {
                        0xC0..=0xDF => 2,
                        0xE0..=0xEF => 3,
                        0xF0..=0xF7 => 4,
                        _ => 1,
                    };
                    let end = (begin + len).min(self.s.len());
                    match std::str::from_utf8(&self.s[begin..end]) {
                        Ok(s) => out.push_str(s),
                        Err(_) => return self.fail(format!("byte 0x{c:02X} in a string is neither ASCII nor UTF-8")),
                    }
                    self.pos = end;
                }
            }
        }
    }

    fn hex(&mut self, n: usize) -> R<u32> {
        let digits = self
            .s
            .get(self.pos..self.pos + n)
            .and_then(|d| std::str::from_utf8(d).ok())
            .filter(|d| d.bytes().all(|b| b.is_ascii_hexdigit()));
        match digits.and_then(|d| u32::from_str_radix(d, 16).ok()) {
            Some(v) => {
                self.pos += n;
                Ok(v)
            }
            None => self.fail(format!("expected {n} hex digits in a string escape")),
        }
    }

    fn take(&mut self, lit: &[u8]) -> bool {
        if self.s.get(self.pos..self.pos + lit.len()) == Some(lit) {
            self.pos += lit.len();
            true
        } else {
            false
        }
    }

    /// After a backslash: `\\`, `\S\c`, `\P?\`, `\X\hh`, `\X2\(hhhh)*\X0\`, `\X4\(hhhhhhhh)*\X0\`.
    fn escape(&mut self, out: &mut String) -> R<()> {
        if self.take(b"\\") {
            out.push('\\');
        } else if self.take(b"S\\") {
            match self.s.get(self.pos) {
                Some(&c) if c.is_ascii() => {
                    self.pos += 1;
                    out.push(char::from(c + 128));
                }
                _ => return self.fail("\\S\\ must be followed by an ASCII character"),
            }
        } else if self.take(b"X\\") {
            let v = self.hex(2)?;
            out.push(char::from(v as u8));
        } else if self.take(b"X2\\") {
            let mut units = Vec::new();
            while !self.take(b"\\X0\\") {
                units.push(self.hex(4)? as u16);
            }
            let s = String::from_utf16(&units).or_else(|_| self.fail("\\X2\\ group is not valid UTF-16"))?;
            out.push_str(&s);
        } else if self.take(b"X4\\") {
            while !self.take(b"\\X0\\") {
                let v = self.hex(8)?;
                out.push(
                    char::from_u32(v)
                        .ok_or(())
                        .or_else(|_| self.fail(format!("\\X4\\ code point {v:X} is not a character")))?,
                );
            }
        } else if self.s.get(self.pos) == Some(&b'P') && self.s.get(self.pos + 2) == Some(&b'\\') {
            self.pos += 3; // code page switch: the \S\ characters are read as ISO 8859-1 regardless
        } else {
            return self
                .fail("unknown escape after '\\' in a string (expected \\\\, \\S\\, \\P?\\, \\X\\, \\X2\\ or \\X4\\)");
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(data: &str) -> String {
        format!(
            "ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION(('x'),'2;1');\nFILE_SCHEMA(('IFC4'));\nENDSEC;\nDATA;\n{data}ENDSEC;\nEND-ISO-10303-21;\n"
        )
    }

    fn one(data: &str) -> Instance {
        let d = parse(&file(data)).unwrap();
        d.instances.into_values().next().unwrap()
    }

    #[test]
    fn strings_decode_every_escape() {
        let i = one(
            r"#1=X('it''s','C:\\a','Br\X2\00FC\X0\cke','\X2\D83CDF09\X0\','\X\E9','\S\i','\X4\0001F309\X0\','a\X2\000A\X0\b','');",
        );
        let s: Vec<&str> = i.attributes.iter().map(|v| v.text().unwrap()).collect();
        assert_eq!(s, ["it's", r"C:\a", "Brücke", "🌉", "é", "é", "🌉", "a\nb", ""]);
    }

    #[test]
    fn the_writer_s_strings_read_back() {
        for v in ["Ærø bru", "it's", r"a\b", "🌉 x", "ÅÄ"] {
            let mut s = String::new();
            crate::ifc::step::string(v, &mut s);
            let i = one(&format!("#7=IFCLABEL({s});\n"));
            assert_eq!(i.attributes[0].text(), Some(v));
        }
    }

    #[test]
    fn numbers_enums_lists_and_typed_values() {
        let i = one(
            "#12=IFCTHING($,.ELEMENT.,*,IFCBOOLEAN(.T.),(#1,#2),((1,2,3),(4,5,6)),1.,-1.5E-20,6612345.6789,-7,\"0FF\",());\n",
        );
        assert_eq!(i.id, 12);
        assert_eq!(i.keyword, "IFCTHING");
        use Value::*;
        assert_eq!(i.attributes[0], Null);
        assert_eq!(i.attributes[1], Enum("ELEMENT".into()));
        assert_eq!(i.attributes[2], Derived);
        assert_eq!(i.attributes[3], Typed("IFCBOOLEAN".into(), Box::new(Enum("T".into()))));
        assert_eq!(i.attributes[4], List(vec![Ref(1), Ref(2)]));
        assert_eq!(
            i.attributes[5],
            List(vec![List(vec![Integer(1), Integer(2), Integer(3)]), List(vec![Integer(4), Integer(5), Integer(6)])])
        );
        assert_eq!(i.attributes[6], Real(1.0));
        assert_eq!(i.attributes[7], Real(-1.5e-20));
        assert_eq!(i.attributes[8], Real(6612345.6789));
        assert_eq!(i.attributes[9], Integer(-7));
        assert_eq!(i.attributes[10], Binary("0FF".into()));
        assert_eq!(i.attributes[11], List(vec![]));
    }

    #[test]
    fn reals_read_back_bit_exact() {
        for x in [0.1 + 0.2, 1e-20, -0.0, 6612345.6789, 1.23456789e-7, 9.87654321e25, f64::MAX, f64::MIN_POSITIVE] {
            let i = one(&format!("#1=P({});\n", crate::ifc::step::real(x).unwrap()));
            assert_eq!(i.attributes[0].number().unwrap().to_bits(), x.to_bits());
        }
    }

    #[test]
    fn comments_and_line_breaks_are_skipped() {
        let d = parse(&file("/* a\ncomment */\n#1=A(\n'x\ny',\n2);\n#2=B();\n")).unwrap();
        assert_eq!(d.get(1).unwrap().attributes[0].text(), Some("xy"));
        assert_eq!(d.get(1).unwrap().line, 9);
        assert_eq!(d.get(2).unwrap().line, 13);
    }

    fn error(data: &str) -> ParseError {
        parse(&file(data)).unwrap_err()
    }

    #[test]
    fn bad_input_names_the_line_and_the_reason() {
        let e = error("#1=A(1.);\n#2=B(1,,2);\n");
        assert_eq!(e.line, 8);
        assert!(e.reason.contains("expected a value, found ','"), "{e}");
        let e = error("#1=A('open);\n#2=B();\n");
        assert_eq!(e.line, 7, "{e}");
        assert!(e.reason.contains("not closed"), "{e}");
        let e = error("#1=A(.X);\n");
        assert!(e.reason.contains(".NAME."), "{e}");
        let e = error("#1=A('\\Q');\n");
        assert!(e.reason.contains("unknown escape"), "{e}");
        let e = error("#1=A('\\X2\\00F\\X0\\');\n");
        assert!(e.reason.contains("hex digits"), "{e}");
        let e = error("#1=A(1);\n#1=B(2);\n");
        assert_eq!(e.line, 8);
        assert!(e.reason.contains("defined twice"), "{e}");
        let e = error("#1=(A()B());\n");
        assert!(e.reason.contains("complex"), "{e}");
        let e = error("#1=A(1)\n#2=B();\n");
        assert_eq!(e.line, 8);
        assert!(e.reason.contains("expected ';'"), "{e}");
        let e = parse("ISO-10303-21;\nHEADER;\nENDSEC;\nDATA;\n#1=A((1,2),").unwrap_err();
        assert!(e.reason.contains("the end of the file"), "{e}");
        assert!(parse("garbage").unwrap_err().reason.contains("expected ISO-10303-21"));
    }
}
