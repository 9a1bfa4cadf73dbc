//! A name with an apostrophe and a non-ASCII letter, end to end: the project name of the run reaches every
//! output that names the bridge, each in its own escaping, and reads back as the same text; an element name
//! likewise through `asbuilt export`. A writer that forgets STEP's `''` produces a file no IFC reader opens;
//! one that escapes twice shows `l''Île` or `l&amp;#39;` to the user.

use super::{NAME, json, runs};
use crate::common::{run_ok, scratch};

/// Decodes a STEP string literal's body (ISO 10303-21 §6.4.3): `''` is `'`, `\\` is `\`, `\X2\hhhh…\X0\`
/// holds UTF-16 code units as hex, `\X\hh` one ISO 8859-1 byte.
fn step_decode(s: &str) -> String {
    let (mut out, mut rest) = (String::new(), s);
    while let Some(c) = rest.chars().next() {
        if let Some(r) = rest.strip_prefix("''") {
            out.push('\'');
            rest = r;
        } else if let Some(r) = rest.strip_prefix("\\\\") {
            out.push('\\');
            rest = r;
        } else if let Some(r) = rest.strip_prefix("\\X2\\") {
            let end = r.find("\\X0\\").expect("\\X2\\ closed by \\X0\\");
            let units: Vec<u16> =
                (0..end / 4).map(|k| u16::from_str_radix(&r[4 * k..4 * k + 4], 16).expect("hex")).collect();
            out.push_str(&String::from_utf16(&units).expect("UTF-16"));
            rest = &r[end + 4..];
        } else if let Some(r) = rest.strip_prefix("\\X\\") {
            out.push(u8::from_str_radix(&r[..2], 16).expect("hex") as char);
            rest = &r[2..];
        } else {
            assert!(c.is_ascii() && c != '\'', "unescaped {c:?} in a STEP string: {s}");
            out.push(c);
            rest = &rest[c.len_utf8()..];
        }
    }
    out
}

/// The string literals of one STEP entity line, decoded, in order.
fn step_strings(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let b = line.as_bytes();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'\'' {
            let start = i + 1;
            let mut j = start;
            loop {
                assert!(j < b.len(), "unterminated string in {line}");
                if b[j] == b'\'' {
                    if b.get(j + 1) == Some(&b'\'') {
                        j += 2;
                        continue;
                    }
                    break;
                }
                j += 1;
            }
            out.push(step_decode(&line[start..j]));
            i = j + 1;
        } else {
            i += 1;
        }
    }
    out
}

/// Every string value anywhere in a JSON document.
fn json_strings<'a>(v: &'a serde_json::Value, out: &mut Vec<&'a str>) {
    match v {
        serde_json::Value::String(s) => out.push(s),
        serde_json::Value::Array(a) => a.iter().for_each(|x| json_strings(x, out)),
        serde_json::Value::Object(o) => o.values().for_each(|x| json_strings(x, out)),
        _ => {}
    }
}

/// The JSON chunk of a GLB (glTF 2.0 §4.4: 12-byte header, then chunk length, type `JSON`, data).
fn glb_json(b: &[u8]) -> serde_json::Value {
    assert_eq!(&b[0..4], b"glTF");
    let len = u32::from_le_bytes(b[12..16].try_into().unwrap()) as usize;
    assert_eq!(&b[16..20], b"JSON");
    serde_json::from_slice(&b[20..20 + len]).unwrap()
}

#[test]
fn the_project_name_reaches_every_output_intact() {
    let out = &runs().one;
    let ifc_escaped = "'Pont de l''\\X2\\00CE\\X0\\le'";
    for ifc in ["bridge.ifc", "bridge_ifc4x3.ifc"] {
        let text = std::fs::read_to_string(out.join(ifc)).unwrap();
        let project = text.lines().find(|l| l.contains("=IFCPROJECT(")).expect("an IfcProject");
        assert!(project.contains(ifc_escaped), "{ifc}: {project}");
        assert_eq!(step_strings(project)[1], NAME, "{ifc}: {project}");
        // Nothing in the file is raw UTF-8: STEP files are 7-bit.
        assert!(text.is_ascii(), "{ifc} holds bytes outside ASCII");
    }
    for (file, v) in [
        ("bridge.gltf", json(&out.join("bridge.gltf"))),
        ("bridge.glb", glb_json(&std::fs::read(out.join("bridge.glb")).unwrap())),
    ] {
        let mut s = Vec::new();
        json_strings(&v, &mut s);
        assert!(s.contains(&NAME), "{file}: no string is exactly {NAME:?}");
        assert!(!s.iter().any(|x| x.contains("l''") || x.contains("&#")), "{file}: an escape leaked into a name");
    }
    let usd = std::fs::read_to_string(out.join("bridge.usda")).unwrap();
    assert!(usd.contains(&format!("displayName = \"{NAME}\"")), "USD displayName");
    assert_eq!(json(&out.join("elements.json"))["bridge"], NAME);
    assert_eq!(json(&out.join("inspect/report.json"))["bridge"], NAME);
    let html = std::fs::read_to_string(out.join("inspect/report.html")).unwrap();
    let html_ok = ["Pont de l'Île", "Pont de l&#39;Île", "Pont de l&#x27;Île", "Pont de l&apos;Île"];
    assert!(html_ok.iter().any(|n| html.contains(n)), "report.html does not name the bridge");
    assert!(!html.contains("l&amp;"), "report.html escapes the apostrophe twice");
}

#[test]
fn an_element_name_with_an_apostrophe_through_ifc_gltf_and_usd() {
    let d = scratch("e2e", "element-name");
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/elements_small.json");
    let mut set: serde_json::Value = serde_json::from_slice(&std::fs::read(src).unwrap()).unwrap();
    let name = "Pier 1 (l'amont) – Süd";
    let pier = set["elements"].as_array_mut().unwrap().iter_mut().find(|e| e["id"] == "pier_1").unwrap();
    pier["name"] = name.into();
    std::fs::write(d.join("elements.json"), serde_json::to_vec(&set).unwrap()).unwrap();
    run_ok(&["export", "--elements", "elements.json", "--out", "b.ifc", "--out", "b.gltf", "--out", "b.usda"], &d);
    let ifc = std::fs::read_to_string(d.join("b.ifc")).unwrap();
    let column = ifc.lines().find(|l| l.contains("=IFCCOLUMN(") && l.contains("'pier_1'")).expect("pier_1's column");
    assert!(column.contains("(l''amont)"), "{column}");
    assert!(step_strings(column).iter().any(|s| s == name), "{column}");
    let mut s = Vec::new();
    let gltf = json(&d.join("b.gltf"));
    json_strings(&gltf, &mut s);
    assert!(s.contains(&name), "glTF: no string is exactly {name:?}");
    let usd = std::fs::read_to_string(d.join("b.usda")).unwrap();
    assert!(usd.contains(&format!("displayName = \"{name}\"")), "USD: {name:?} not a displayName");
}

#[test]
fn the_step_decoder_is_not_vacuous() {
    assert_eq!(step_decode("Pont de l''\\X2\\00CE\\X0\\le"), NAME);
    assert_eq!(step_strings("#1=IFCX('a''b',$,'\\X2\\00FC00E9\\X0\\');"), ["a'b", "üé"]);
}
