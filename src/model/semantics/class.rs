//! The IFC class every format gives an element: entity, predefined type and, where the schema has no
//! fitting type, the USERDEFINED object type. IFC4 and IFC 4.3 differ here ([`Schema`]); glTF and USD carry
//! the IFC4 class, as the IFC4 file is the one every importer reads.

use crate::element::ElementClass;
use serde::Serialize;

/// The IFC schema written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub enum Schema {
    /// IFC4 ADD2 TC1, Reference View (the default: what every importer reads).
    #[default]
    Ifc4,
    /// IFC4X3 ADD2 (ISO 16739-1:2024), with bridge classes and the alignment.
    Ifc4x3,
}

impl Schema {
    /// The FILE_SCHEMA identifier.
    pub fn identifier(self) -> &'static str {
        match self {
            Schema::Ifc4 => "IFC4",
            Schema::Ifc4x3 => "IFC4X3_ADD2",
        }
    }
}

impl std::str::FromStr for Schema {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Schema, String> {
        match s.to_ascii_uppercase().as_str() {
            "IFC4" => Ok(Schema::Ifc4),
            "IFC4X3" | "IFC4X3_ADD2" => Ok(Schema::Ifc4x3),
            _ => Err(format!("unknown IFC schema '{s}' (use IFC4 or IFC4X3)")),
        }
    }
}

/// An element's IFC class as written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct IfcClass {
    /// The entity ("IfcBeam").
    pub entity: &'static str,
    /// Its PredefinedType ("GIRDER_SEGMENT", or "USERDEFINED" where the schema has none that fits).
    pub predefined_type: &'static str,
    /// The ObjectType that names a USERDEFINED type; `None` otherwise.
    pub object_type: Option<&'static str>,
}

impl IfcClass {
    /// The class of an element class in `schema`. IFC4 has no girder segment or pier stem; 4.3 does. A
    /// cylindrical foundation under the piers is a PAD_FOOTING in both ("transfers the load of a single
    /// column or pier"; CAISSON_FOUNDATION is deprecated in 4.3).
    pub fn of(class: ElementClass, schema: Schema) -> IfcClass {
        let (entity, predefined_type, object_type) = match (class, schema) {
            (ElementClass::Girder, Schema::Ifc4) => ("IfcBeam", "USERDEFINED", Some("GIRDER_SEGMENT")),
            (ElementClass::Girder, Schema::Ifc4x3) => ("IfcBeam", "GIRDER_SEGMENT", None),
            (ElementClass::Pier, Schema::Ifc4) => ("IfcColumn", "COLUMN", None),
            (ElementClass::Pier, Schema::Ifc4x3) => ("IfcColumn", "PIERSTEM", None),
            (ElementClass::Foundation, _) => ("IfcFooting", "PAD_FOOTING", None),
            (ElementClass::Terrain, _) => ("IfcGeographicElement", "TERRAIN", None),
            (ElementClass::Other, _) => ("IfcBuildingElementProxy", "NOTDEFINED", None),
        };
        IfcClass { entity, predefined_type, object_type }
    }
}
