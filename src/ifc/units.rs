//! The units an IFC file is written in: its IfcUnitAssignment (length and plane angle) and the map unit of
//! its IfcProjectedCRS, each as the factor to SI (metres, radians).
//!
//! Other tools write millimetres (Revit, Tekla, most European exports), feet or inches (US Revit templates)
//! or metres; a reader that assumed metres put a millimetre beam 1000 times too far away. The factors follow
//! the units as IFC defines them: an IfcSIUnit is its prefix times the base unit; an IfcConversionBasedUnit
//! is its ConversionFactor's value times the factor of that measure's own unit, which may be conversion
//! based in turn (an inch defined through the foot, the foot through the metre).

use super::step_read::{Data, Instance, Value};

type W<T> = std::result::Result<T, String>;

/// The factors of a file's units.
#[derive(Debug, Clone, PartialEq)]
pub struct Units {
    /// Metres per length unit of the file (0.001 for millimetres, 0.0254 for inches).
    pub length: f64,
    /// The length unit as the file names it, for messages ("MILLI METRE", "INCH").
    pub length_name: String,
    /// Radians per plane-angle unit of the file (π/180 for degrees).
    pub plane_angle: f64,
}

/// Metres per map unit of the IfcProjectedCRS `crs` (its MapUnit), or `None` when it names none (the
/// map unit is then the project's length unit).
pub fn map_unit(data: &Data, crs: &Instance) -> W<Option<f64>> {
    match crs.attributes.get(6) {
        Some(Value::Ref(u)) => Ok(Some(factor(data, *u, "LENGTHUNIT", 0)?.1)),
        _ => Ok(None),
    }
}

/// The units of the file's (first) IfcProject; metres and radians where it assigns none, with a warning.
pub fn units(data: &Data, warnings: &mut Vec<String>) -> W<Units> {
    let mut out = Units { length: 1.0, length_name: "METRE".into(), plane_angle: 1.0 };
    let project = data.instances.values().filter(|i| i.keyword == "IFCPROJECT").min_by_key(|i| i.id);
    let assignment = project.and_then(|p| p.attributes.get(8)).and_then(Value::reference);
    let Some(assignment) = assignment else {
        warnings.push("no IfcUnitAssignment on the IfcProject: lengths are taken as metres".into());
        return Ok(out);
    };
    let a = data.get(assignment).ok_or_else(|| format!("#{assignment} is referenced but not defined"))?;
    let mut found_length = false;
    for u in a.attributes.first().and_then(Value::list).unwrap_or_default().iter().filter_map(Value::reference) {
        let Some(kind) = unit_type(data, u) else { continue };
        match kind.as_str() {
            "LENGTHUNIT" => {
                (out.length_name, out.length) = factor(data, u, "LENGTHUNIT", 0)?;
                found_length = true;
            }
            "PLANEANGLEUNIT" => out.plane_angle = factor(data, u, "PLANEANGLEUNIT", 0)?.1,
            _ => {}
        }
    }
    if !found_length {
        warnings.push(format!("#{assignment} IfcUnitAssignment has no length unit: lengths are taken as metres"));
    }
    Ok(out)
}

/// The UnitType of a named unit (IfcSIUnit, IfcConversionBasedUnit…), `None` for derived and monetary units.
fn unit_type(data: &Data, id: u32) -> Option<String> {
    let u = data.get(id)?;
    match u.keyword.as_str() {
        "IFCSIUNIT" | "IFCCONVERSIONBASEDUNIT" | "IFCCONVERSIONBASEDUNITWITHOFFSET" | "IFCCONTEXTDEPENDENTUNIT" => {
            match u.attributes.get(1) {
                Some(Value::Enum(e)) => Some(e.clone()),
                _ => None,
            }
        }
        _ => None,
    }
}

/// SI prefixes (IfcSIPrefix).
fn prefix(p: &str) -> Option<f64> {
    Some(match p {
        "EXA" => 1e18,
        "PETA" => 1e15,
        "TERA" => 1e12,
        "GIGA" => 1e9,
        "MEGA" => 1e6,
        "KILO" => 1e3,
        "HECTO" => 1e2,
        "DECA" => 1e1,
        "DECI" => 1e-1,
        "CENTI" => 1e-2,
        "MILLI" => 1e-3,
        "MICRO" => 1e-6,
        "NANO" => 1e-9,
        "PICO" => 1e-12,
        "FEMTO" => 1e-15,
        "ATTO" => 1e-18,
        _ => return None,
    })
}

/// The name and SI factor of unit `id`, which must be of `kind` (LENGTHUNIT, PLANEANGLEUNIT).
fn factor(data: &Data, id: u32, kind: &str, depth: usize) -> W<(String, f64)> {
    if depth > 8 {
        return Err(format!("#{id}: units defined through more than 8 other units (a cycle?)"));
    }
    let u = data.get(id).ok_or_else(|| format!("#{id} is referenced but not defined"))?;
    let enum_at = |k: usize| match u.attributes.get(k) {
        Some(Value::Enum(e)) => Some(e.as_str()),
        _ => None,
    };
    if unit_type(data, id).as_deref() != Some(kind) {
        return Err(format!("#{id} {} is not a {kind}", u.keyword));
    }
    match u.keyword.as_str() {
        "IFCSIUNIT" => {
            let name = enum_at(3).ok_or_else(|| format!("#{id} IfcSIUnit has no Name"))?;
            let base = match (kind, name) {
                ("LENGTHUNIT", "METRE") | ("PLANEANGLEUNIT", "RADIAN") => 1.0,
                _ => return Err(format!("#{id} IfcSIUnit {name} is not a {kind}")),
            };
            let (p, label) = match enum_at(2) {
                None => (1.0, name.to_string()),
                Some(p) => {
                    (prefix(p).ok_or_else(|| format!("#{id} IfcSIUnit: unknown prefix .{p}."))?, format!("{p} {name}"))
                }
            };
            Ok((label, p * base))
        }
        "IFCCONVERSIONBASEDUNIT" | "IFCCONVERSIONBASEDUNITWITHOFFSET" => {
            let name = u.attributes.get(2).and_then(Value::text).unwrap_or("?").to_string();
            let m = u
                .attributes
                .get(3)
                .and_then(Value::reference)
                .and_then(|m| data.get(m))
                .filter(|m| m.keyword == "IFCMEASUREWITHUNIT")
                .ok_or_else(|| format!("#{id} {} '{name}' has no IfcMeasureWithUnit", u.keyword))?;
            let value = match m.attributes.first() {
                Some(Value::Typed(_, v)) => v.number(),
                Some(v) => v.number(),
                None => None,
            }
            .filter(|v| v.is_finite() && *v > 0.0)
            .ok_or_else(|| format!("#{} IfcMeasureWithUnit: ValueComponent is not a positive number", m.id))?;
            let base = m
                .attributes
                .get(1)
                .and_then(Value::reference)
                .ok_or_else(|| format!("#{} IfcMeasureWithUnit has no UnitComponent", m.id))?;
            Ok((name, value * factor(data, base, kind, depth + 1)?.1))
        }
        other => Err(format!("#{id} {other} is a context-dependent unit: its size is not known")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ifc::step_read::parse;

    fn read(units: &str) -> (Units, Vec<String>) {
        let text = format!(
            "ISO-10303-21;\nHEADER;\nENDSEC;\nDATA;\n{units}\n#100=IFCPROJECT('x',$,'P',$,$,$,$,$,#99);\nENDSEC;\nEND-ISO-10303-21;\n"
        );
        let mut w = Vec::new();
        (units_of(&parse(&text).unwrap(), &mut w), w)
    }

    fn units_of(d: &Data, w: &mut Vec<String>) -> Units {
        units(d, w).unwrap()
    }

    #[test]
    fn si_prefixes_and_conversion_chains() {
        let (u, w) = read(
            "#1=IFCSIUNIT(*,.LENGTHUNIT.,.MILLI.,.METRE.);#2=IFCSIUNIT(*,.PLANEANGLEUNIT.,$,.RADIAN.);#99=IFCUNITASSIGNMENT((#1,#2));",
        );
        assert_eq!((u.length, u.plane_angle, u.length_name.as_str()), (1e-3, 1.0, "MILLI METRE"));
        assert!(w.is_empty());
        // An inch through the foot through the metre, and degrees.
        let (u, _) = read(
            "#1=IFCSIUNIT(*,.LENGTHUNIT.,$,.METRE.);#2=IFCMEASUREWITHUNIT(IFCLENGTHMEASURE(0.3048),#1);\
             #3=IFCCONVERSIONBASEDUNIT(#9,.LENGTHUNIT.,'FOOT',#2);#4=IFCMEASUREWITHUNIT(IFCLENGTHMEASURE(0.0833333333333333),#3);\
             #5=IFCCONVERSIONBASEDUNIT(#9,.LENGTHUNIT.,'INCH',#4);#6=IFCSIUNIT(*,.PLANEANGLEUNIT.,$,.RADIAN.);\
             #7=IFCMEASUREWITHUNIT(IFCPLANEANGLEMEASURE(0.0174532925199433),#6);#8=IFCCONVERSIONBASEDUNIT(#9,.PLANEANGLEUNIT.,'DEGREE',#7);\
             #9=IFCDIMENSIONALEXPONENTS(1,0,0,0,0,0,0);#99=IFCUNITASSIGNMENT((#5,#8));",
        );
        assert!((u.length - 0.0254).abs() < 1e-15, "{}", u.length);
        assert_eq!(u.length_name, "INCH");
        assert!((u.plane_angle - std::f64::consts::PI / 180.0).abs() < 1e-15);
    }

    #[test]
    fn missing_and_broken_units_are_said() {
        let (u, w) = read("#99=IFCUNITASSIGNMENT(());");
        assert_eq!(u.length, 1.0);
        assert!(w[0].contains("no length unit"), "{w:?}");
        let text = "ISO-10303-21;\nHEADER;\nENDSEC;\nDATA;\n#1=IFCSIUNIT(*,.LENGTHUNIT.,.MILI.,.METRE.);#99=IFCUNITASSIGNMENT((#1));#100=IFCPROJECT('x',$,'P',$,$,$,$,$,#99);\nENDSEC;\nEND-ISO-10303-21;\n";
        let e = units(&parse(text).unwrap(), &mut Vec::new()).unwrap_err();
        assert!(e.contains("#1") && e.contains("MILI"), "{e}");
        let text = text.replace(".MILI.,.METRE.", "$,.SQUARE_METRE.");
        let e = units(&parse(&text).unwrap(), &mut Vec::new()).unwrap_err();
        assert!(e.contains("SQUARE_METRE is not a LENGTHUNIT"), "{e}");
    }
}
