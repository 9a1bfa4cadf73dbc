//! A small, typed ISO 10303-21 (STEP physical file) writer.
//!
//! Entities are Rust structs whose fields are the EXPRESS attributes in schema order (declared with
//! [`entities!`](crate::entities) in [`super::entities`]); [`StepFile::add`] encodes one, assigns the next
//! instance id and returns it, so references always point backwards and no id is written by hand. The
//! encoding follows ISO 10303-21 exactly where IfcOpenShell is lenient or silent (ifc-notes §1):
//! - reals always carry a '.', exponents are uppercase (`1.E-20`), NaN and infinities are refused;
//! - strings escape `'` as `''` and `\` as `\\`, and everything outside printable ASCII goes out as
//!   `\X2\…\X0\` UTF-16 (raw UTF-8 is silently dropped by IfcOpenShell 0.9);
//! - enums `.X.`, booleans `.T.`/`.F.`, unset `$`, derived `*`, typed select values wrapped (`IFCLABEL('x')`).

use std::fmt::Write as _;

/// Why a value could not be encoded: which attribute, and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct StepError(pub String);

impl StepError {
    fn within(self, what: &str) -> StepError {
        StepError(format!("{what}.{}", self.0))
    }
}

impl std::fmt::Display for StepError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// What encoding returns: the value, or which attribute could not be written and why.
pub type Result<T> = std::result::Result<T, StepError>;

/// An entity instance name (`#n`), handed out by [`StepFile::add`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Id(u32);

/// An enumeration value, written `.NAME.`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Enum(pub &'static str);

/// A derived attribute re-declared in a subtype, written `*`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Derived;

/// A value of a SELECT type that must be written with its type name, e.g. `IFCLENGTHMEASURE(0.5)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Typed<T> {
    /// The EXPRESS type name, upper case (`IFCLABEL`).
    pub type_name: &'static str,
    /// The value, written inside the type name's parentheses.
    pub value: T,
}

/// Something that can be written as a STEP attribute value.
pub trait ToStep {
    /// Appends the value's STEP encoding to `out`; an error names what cannot be encoded (NaN, infinities).
    fn write_step(&self, out: &mut String) -> Result<()>;
}

impl ToStep for f64 {
    fn write_step(&self, out: &mut String) -> Result<()> {
        out.push_str(&real(*self)?);
        Ok(())
    }
}

impl ToStep for i64 {
    fn write_step(&self, out: &mut String) -> Result<()> {
        let _ = write!(out, "{self}");
        Ok(())
    }
}

impl ToStep for u32 {
    fn write_step(&self, out: &mut String) -> Result<()> {
        let _ = write!(out, "{self}");
        Ok(())
    }
}

impl ToStep for bool {
    fn write_step(&self, out: &mut String) -> Result<()> {
        out.push_str(if *self { ".T." } else { ".F." });
        Ok(())
    }
}

impl ToStep for str {
    fn write_step(&self, out: &mut String) -> Result<()> {
        string(self, out);
        Ok(())
    }
}

impl ToStep for String {
    fn write_step(&self, out: &mut String) -> Result<()> {
        self.as_str().write_step(out)
    }
}

impl<T: ToStep + ?Sized> ToStep for &T {
    fn write_step(&self, out: &mut String) -> Result<()> {
        (**self).write_step(out)
    }
}

impl ToStep for Id {
    fn write_step(&self, out: &mut String) -> Result<()> {
        let _ = write!(out, "#{}", self.0);
        Ok(())
    }
}

impl ToStep for Enum {
    fn write_step(&self, out: &mut String) -> Result<()> {
        let _ = write!(out, ".{}.", self.0);
        Ok(())
    }
}

impl ToStep for Derived {
    fn write_step(&self, out: &mut String) -> Result<()> {
        out.push('*');
        Ok(())
    }
}

impl<T: ToStep> ToStep for Typed<T> {
    fn write_step(&self, out: &mut String) -> Result<()> {
        out.push_str(self.type_name);
        out.push('(');
        self.value.write_step(out)?;
        out.push(')');
        Ok(())
    }
}

impl<T: ToStep> ToStep for Option<T> {
    fn write_step(&self, out: &mut String) -> Result<()> {
        match self {
            Some(v) => v.write_step(out),
            None => {
                out.push('$');
                Ok(())
            }
        }
    }
}

fn list<'a, T: ToStep + 'a>(items: impl IntoIterator<Item = &'a T>, out: &mut String) -> Result<()> {
    out.push('(');
    for (i, v) in items.into_iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        v.write_step(out).map_err(|e| StepError(format!("[{i}]{}", e.0)))?;
    }
    out.push(')');
    Ok(())
}

impl<T: ToStep> ToStep for Vec<T> {
    fn write_step(&self, out: &mut String) -> Result<()> {
        list(self, out)
    }
}

impl<T: ToStep, const N: usize> ToStep for [T; N] {
    fn write_step(&self, out: &mut String) -> Result<()> {
        list(self, out)
    }
}

/// A REAL per ISO 10303-21: shortest round-trip digits, always a '.', exponent form `1.5E-20` outside
/// 1e-6 ≤ |x| < 1e16; non-finite values are refused.
pub fn real(x: f64) -> Result<String> {
    if !x.is_finite() {
        return Err(StepError(format!(": {x} is not a finite number")));
    }
    let magnitude = if x == 0.0 { 0 } else { x.abs().log10().floor() as i32 };
    if (-6..16).contains(&magnitude) {
        let mut s = format!("{x}");
        if !s.contains('.') {
            s.push('.');
        }
        return Ok(s);
    }
    let s = format!("{x:E}");
    let (mantissa, exponent) = s.split_once('E').unwrap_or((&s, "0"));
    let dot = if mantissa.contains('.') { "" } else { "." };
    Ok(format!("{mantissa}{dot}E{exponent}"))
}

/// Appends a STEP string literal: quotes doubled, backslashes doubled, printable ASCII as is, every run of
/// other characters as one `\X2\` group of 4-hex-digit UTF-16 units, those beyond U+FFFF as `\X4\`.
pub fn string(s: &str, out: &mut String) {
    out.push('\'');
    let mut wide = false;
    for c in s.chars() {
        let plain = (' '..='~').contains(&c);
        if plain && wide {
            out.push_str("\\X0\\");
            wide = false;
        }
        match c {
            '\'' => out.push_str("''"),
            '\\' => out.push_str("\\\\"),
            _ if plain => out.push(c),
            // Beyond the Basic Multilingual Plane: `\X4\` with 8 hex digits (ISO 10303-21; IfcOpenShell drops
            // UTF-16 surrogate pairs inside `\X2\`).
            _ if u32::from(c) > 0xFFFF => {
                if wide {
                    out.push_str("\\X0\\");
                    wide = false;
                }
                let _ = write!(out, "\\X4\\{:08X}\\X0\\", u32::from(c));
            }
            _ => {
                if !wide {
                    out.push_str("\\X2\\");
                    wide = true;
                }
                let mut units = [0u16; 2];
                for u in c.encode_utf16(&mut units) {
                    let _ = write!(out, "{u:04X}");
                }
            }
        }
    }
    if wide {
        out.push_str("\\X0\\");
    }
    out.push('\'');
}

/// An entity type: its keyword and its attributes in schema order.
pub trait Entity {
    /// The upper-case entity name written before the attributes (`IFCBEAM`).
    const KEYWORD: &'static str;
    /// Writes the attributes, comma separated, without the parentheses.
    fn write_attributes(&self, out: &mut String) -> Result<()>;
}

/// Declares entity structs: fields are the attributes in schema order, each of a [`ToStep`] type. Each
/// struct and field is documented as the entity or attribute it writes (the schema says what they mean),
/// followed by the declaration's own doc comments.
#[macro_export]
macro_rules! entities {
    ($( $(#[$doc:meta])* $name:ident = $keyword:literal { $( $(#[$fdoc:meta])* $field:ident : $ty:ty ),* $(,)? } )*) => {
        $(
            #[doc = concat!("The entity `", $keyword, "`, its attributes in schema order.")]
            #[doc = ""]
            $(#[$doc])*
            #[derive(Debug, Clone, PartialEq)]
            pub struct $name {
                $(
                    #[doc = concat!("The attribute `", stringify!($field), "`.")]
                    $(#[$fdoc])*
                    pub $field: $ty,
                )*
            }

            impl $crate::ifc::step::Entity for $name {
                const KEYWORD: &'static str = $keyword;
                #[allow(unused_assignments, unused_mut, unused_variables)]
                fn write_attributes(&self, out: &mut String) -> $crate::ifc::step::Result<()> {
                    let mut first = true;
                    $(
                        if !first { out.push(','); }
                        first = false;
                        $crate::ifc::step::ToStep::write_step(&self.$field, out)
                            .map_err(|e| $crate::ifc::step::StepError(format!("{}{}", stringify!($field), e.0)))?;
                    )*
                    Ok(())
                }
            }
        )*
    };
}

/// The HEADER section.
#[derive(Debug, Clone, PartialEq)]
pub struct Header {
    /// FILE_DESCRIPTION.description: the view definition ("ViewDefinition [ReferenceView_V1.2]").
    pub description: Vec<String>,
    /// FILE_DESCRIPTION.implementation_level ("2;1").
    pub implementation_level: String,
    /// FILE_NAME.name: the file's own name.
    pub name: String,
    /// ISO 8601 date and time.
    pub time_stamp: String,
    /// FILE_NAME.author.
    pub author: Vec<String>,
    /// FILE_NAME.organization.
    pub organization: Vec<String>,
    /// FILE_NAME.preprocessor_version: the software that encoded the file.
    pub preprocessor_version: String,
    /// FILE_NAME.originating_system: the software the data came from.
    pub originating_system: String,
    /// FILE_NAME.authorization.
    pub authorization: String,
    /// FILE_SCHEMA: the schema identifiers ("IFC4").
    pub schema: Vec<String>,
}

/// A STEP file being written: the header plus the DATA section, one instance per [`StepFile::add`].
#[derive(Debug, Clone)]
pub struct StepFile {
    header: Header,
    data: String,
    count: u32,
}

impl StepFile {
    /// An empty file with `header`.
    pub fn new(header: Header) -> Self {
        StepFile { header, data: String::new(), count: 0 }
    }

    /// Encodes `e` as the next instance and returns its id; nothing is written when an attribute fails.
    pub fn add<E: Entity>(&mut self, e: E) -> Result<Id> {
        let id = Id(self.count + 1);
        let mut line = format!("#{}={}(", id.0, E::KEYWORD);
        e.write_attributes(&mut line).map_err(|err| err.within(E::KEYWORD))?;
        line.push_str(");\n");
        self.data.push_str(&line);
        self.count += 1;
        Ok(id)
    }

    /// The whole file text.
    pub fn finish(self) -> String {
        let h = &self.header;
        let strings = |v: &[String]| {
            let mut s = String::new();
            let _ = list(v, &mut s);
            s
        };
        let one = |v: &str| {
            let mut s = String::new();
            string(v, &mut s);
            s
        };
        format!(
            "ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION({},{});\nFILE_NAME({},{},{},{},{},{},{});\nFILE_SCHEMA({});\nENDSEC;\nDATA;\n{}ENDSEC;\nEND-ISO-10303-21;\n",
            strings(&h.description),
            one(&h.implementation_level),
            one(&h.name),
            one(&h.time_stamp),
            strings(&h.author),
            strings(&h.organization),
            one(&h.preprocessor_version),
            one(&h.originating_system),
            one(&h.authorization),
            strings(&h.schema),
            self.data
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(v: &str) -> String {
        let mut out = String::new();
        string(v, &mut out);
        out
    }

    #[test]
    fn reals_always_have_a_dot_and_an_uppercase_exponent() {
        assert_eq!(real(1.0).unwrap(), "1.");
        assert_eq!(real(1e-20).unwrap(), "1.E-20");
        assert_eq!(real(-1.5e-20).unwrap(), "-1.5E-20");
        assert_eq!(real(-0.0).unwrap(), "-0.");
        assert_eq!(real(0.0).unwrap(), "0.");
        assert_eq!(real(6612345.6789).unwrap(), "6612345.6789");
        assert_eq!(real(1.5e-5).unwrap(), "0.000015");
        assert_eq!(real(1e20).unwrap(), "1.E20");
        assert_eq!(real(0.1 + 0.2).unwrap(), "0.30000000000000004");
        for x in [1.0, 1e-20, -0.0, 6612345.6789, 1.23456789e-7, 9.87654321e25, f64::MAX, f64::MIN_POSITIVE] {
            let r = real(x).unwrap();
            assert!(r.contains('.') && !r.contains('e'), "{r}");
            assert_eq!(r.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{r} reads back");
        }
    }

    #[test]
    fn non_finite_reals_are_refused() {
        assert!(real(f64::NAN).is_err());
        assert!(real(f64::INFINITY).is_err());
        assert!(real(f64::NEG_INFINITY).is_err());
    }

    #[test]
    fn strings_escape_quotes_backslashes_and_non_ascii() {
        assert_eq!(s("it's"), "'it''s'");
        assert_eq!(s(r"C:\scans\a.laz"), r"'C:\\scans\\a.laz'");
        assert_eq!(s("Brücke"), r"'Br\X2\00FC\X0\cke'");
        assert_eq!(s("Ærø bru"), r"'\X2\00C6\X0\r\X2\00F8\X0\ bru'");
        assert_eq!(s("🌉"), r"'\X4\0001F309\X0\'");
        assert_eq!(s("ø🌉ø"), r"'\X2\00F8\X0\\X4\0001F309\X0\\X2\00F8\X0\'");
        assert_eq!(s("a\nb"), r"'a\X2\000A\X0\b'");
        assert_eq!(s("ÅÄ"), r"'\X2\00C500C4\X0\'");
        assert_eq!(s(""), "''");
    }

    crate::entities! {
        /// Test entity.
        TestPoint = "IFCCARTESIANPOINT" { coordinates: Vec<f64> }
        TestThing = "IFCTHING" { name: Option<String>, kind: Enum, derived: Derived, value: Option<Typed<bool>>, refs: Vec<Id>, index: Vec<[u32; 3]> }
    }

    #[test]
    fn entities_get_ids_in_order_and_attributes_in_declaration_order() {
        let mut f = StepFile::new(Header {
            description: vec!["ViewDefinition [ReferenceView_V1.2]".into()],
            implementation_level: "2;1".into(),
            name: "x.ifc".into(),
            time_stamp: "2025-01-01T00:00:00".into(),
            author: vec!["a".into()],
            organization: vec!["o".into()],
            preprocessor_version: "p".into(),
            originating_system: "s".into(),
            authorization: "".into(),
            schema: vec!["IFC4".into()],
        });
        let p = f.add(TestPoint { coordinates: vec![0.0, 1.5, -2.0] }).unwrap();
        let value = Some(Typed { type_name: "IFCBOOLEAN", value: true });
        let t = f
            .add(TestThing {
                name: None,
                kind: Enum("ELEMENT"),
                derived: Derived,
                value,
                refs: vec![p],
                index: vec![[1, 2, 3]],
            })
            .unwrap();
        assert_eq!((p.0, t.0), (1, 2));
        let e = f.add(TestPoint { coordinates: vec![0.0, f64::NAN] }).unwrap_err();
        assert_eq!(e.0, "IFCCARTESIANPOINT.coordinates[1]: NaN is not a finite number");
        assert_eq!(f.count, 2, "a refused entity takes no id");
        let text = f.finish();
        assert!(text.contains("FILE_DESCRIPTION(('ViewDefinition [ReferenceView_V1.2]'),'2;1');\n"));
        assert!(
            text.contains("FILE_NAME('x.ifc','2025-01-01T00:00:00',('a'),('o'),'p','s','');\nFILE_SCHEMA(('IFC4'));\n")
        );
        assert!(text.contains("DATA;\n#1=IFCCARTESIANPOINT((0.,1.5,-2.));\n#2=IFCTHING($,.ELEMENT.,*,IFCBOOLEAN(.T.),(#1),((1,2,3)));\nENDSEC;\nEND-ISO-10303-21;\n"), "{text}");
    }
}
