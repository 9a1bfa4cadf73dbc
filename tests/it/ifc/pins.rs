//! Pinned IFC output for the sample elements file: literal GlobalIds and a few exact lines (the project, the
//! georeference, one property). GlobalIds are what a CDE and every BCF topic hold on to between deliveries:
//! a change to their derivation — still valid, still unique, still deterministic, so no other test notices —
//! orphans every issue and comment on the previous model. If a change here is intended, it breaks every
//! consumer's links: say so in the release notes, then update the literals.

use crate::common::{run_ok, scratch};
use std::collections::HashSet;

/// Export of tests/data/elements_small.json ("Sample bridge (Brücke)", EPSG:25832) in `schema`.
fn export(schema: &str) -> String {
    let d = scratch("ifc-pins", schema);
    let e = crate::common::sample_elements();
    run_ok(&["export", "--elements", e.to_str().unwrap(), "--out", "b.ifc", "--schema", schema], &d);
    std::fs::read_to_string(d.join("b.ifc")).unwrap()
}

fn line<'a>(text: &'a str, needle: &str) -> &'a str {
    text.lines().find(|l| l.contains(needle)).unwrap_or_else(|| panic!("no line with {needle}"))
}

/// The GlobalId of the IfcRoot entity on the line holding `needle`.
fn guid<'a>(text: &'a str, needle: &str) -> &'a str {
    let l = line(text, needle);
    let s = &l[l.find("('").unwrap_or_else(|| panic!("{l}")) + 2..];
    &s[..s.find('\'').unwrap()]
}

/// asbuilt's documented derivation (export::guid): UUIDv5, in the namespace UUIDv5(URL,
/// "https://asbuilt.invalid/ifc/globalid"), of "project NUL key", compressed as IfcOpenShell's
/// `guid.compress` does (128 bits as one 2-bit and twenty-one 6-bit digits of `0-9A-Za-z_$`). Written
/// here from that description, not by calling asbuilt.
fn derive(project: &str, key: &str) -> String {
    const A: &[u8] = b"0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz_$";
    let ns = uuid::Uuid::new_v5(&uuid::Uuid::NAMESPACE_URL, b"https://asbuilt.invalid/ifc/globalid");
    let n = uuid::Uuid::new_v5(&ns, format!("{project}\u{0}{key}").as_bytes()).as_u128();
    (0..22).rev().map(|i| A[((n >> (6 * i)) & 63) as usize] as char).collect()
}

const PROJECT: &str = "Sample bridge (Brücke)";

#[test]
fn ifc4_globalids_and_key_lines_are_pinned() {
    let t = export("IFC4");
    assert_eq!(
        line(&t, "=IFCPROJECT("),
        "#15=IFCPROJECT('3AUBn5pWHK5BLV2vr_OeUk',$,'Sample bridge (Br\\X2\\00FC\\X0\\cke)','As-built model from \
         terrestrial laser scans',$,$,'As built',(#10),#6);"
    );
    assert_eq!(line(&t, "=IFCMAPCONVERSION("), "#13=IFCMAPCONVERSION(#10,#12,512346.,6612345.,248.,1.,0.,1.);");
    assert_eq!(
        line(&t, "=IFCPROJECTEDCRS("),
        "#12=IFCPROJECTEDCRS('EPSG:25832','ETRS89 / UTM zone 32N','ETRS89',$,'UTM','32N',#1);"
    );
    assert_eq!(line(&t, "'StrengthClass'"), "#50=IFCPROPERTYSINGLEVALUE('StrengthClass',$,IFCLABEL('C35/45'),$);");
    for (needle, want) in [
        ("=IFCSITE(", "2YWHkp1IjScfv5nkSc4060"),
        ("=IFCBUILDING(", "286JvRz8zQS9A3GbvM9s05"),
        ("'girder_segment_1',.USERDEFINED.", "0oq3zkn49L9guy05Wv9FWp"),
        ("'girder_segment_3',.USERDEFINED.", "01BX3rg6nNURRxgq11lrrw"),
        ("'pier_1',.COLUMN.", "3E80FPygDIl9HDyO07c_NE"),
        ("'pier_2',.COLUMN.", "18dvXBVzXK7gD8_DWvrA5T"),
        ("#48=IFCPROPERTYSET(", "1JQ9RCr2XP6fF3a0$2nwDk"),
    ] {
        assert_eq!(guid(&t, needle), want, "GlobalId of {needle}");
    }
    // The same literals follow from the documented derivation.
    for (needle, key) in [
        ("=IFCPROJECT(", "project"),
        ("=IFCSITE(", "site"),
        ("=IFCBUILDING(", "building"),
        ("#48=IFCPROPERTYSET(", "girder_segment_1/pset/Pset_BeamCommon"),
        ("'girder_segment_1',.USERDEFINED.", "girder_segment_1"),
        ("'pier_1',.COLUMN.", "pier_1"),
        ("'pier_2',.COLUMN.", "pier_2"),
    ] {
        assert_eq!(guid(&t, needle), derive(PROJECT, key), "{key}");
    }
    // Every GlobalId in the file is unique.
    let ids: Vec<&str> = t
        .lines()
        .filter(|l| {
            l.contains("=IFC") && l.split_once("('").is_some_and(|(_, r)| r.len() > 23 && r.as_bytes()[22] == b'\'')
        })
        .map(|l| &l[l.find("('").unwrap() + 2..][..22])
        .collect();
    assert!(ids.len() > 20, "{} GlobalIds", ids.len());
    assert_eq!(ids.iter().collect::<HashSet<_>>().len(), ids.len(), "GlobalIds repeat");
}

#[test]
fn ifc4x3_shares_the_globalids_of_ifc4() {
    let t = export("IFC4X3");
    assert_eq!(guid(&t, "=IFCPROJECT("), "3AUBn5pWHK5BLV2vr_OeUk");
    assert_eq!(line(&t, "=IFCMAPCONVERSION("), "#14=IFCMAPCONVERSION(#10,#13,512346.,6612345.,248.,1.,0.,1.);");
    // The IFC4 file's IfcBuilding is the IFC 4.3 file's IfcBridge: one object, one GlobalId.
    assert_eq!(guid(&t, "=IFCBRIDGE("), "286JvRz8zQS9A3GbvM9s05");
    assert_eq!(guid(&t, "'pier_1',.PIERSTEM."), "3E80FPygDIl9HDyO07c_NE");
    assert_eq!(guid(&t, "'girder_segment_1',.GIRDER_SEGMENT."), "0oq3zkn49L9guy05Wv9FWp");
    assert_eq!(guid(&t, "=IFCALIGNMENT("), "2V_zn0kFHQVum8Cw0Vcqpq");
}

#[test]
fn the_independent_derivation_is_ifcopenshells_compress() {
    // ifcopenshell.guid.compress of a known UUID (as in export::guid's own unit test): the test's copy of
    // the algorithm is right, so its agreement above means something.
    let n = uuid::Uuid::parse_str("3f2504e0-4f89-11d3-9a0c-0305e82c3301").unwrap().as_u128();
    const A: &[u8] = b"0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz_$";
    let g: String = (0..22).rev().map(|i| A[((n >> (6 * i)) & 63) as usize] as char).collect();
    assert_eq!(g, "0$9GJWJuaHqveC0mNeB3C1");
}
