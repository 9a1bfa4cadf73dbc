//! The IFC4 ADD2 TC1 entities asbuilt writes, one struct each, attributes in schema order
//! (ifc-notes §3, checked against the schema compiled into IfcOpenShell 0.9).

use super::step::{Derived, Enum, Id, Result, ToStep, Typed};

/// The typed property values of the model's semantics, written here with their type names.
pub use crate::model::semantics::Measure;

impl ToStep for Measure {
    fn write_step(&self, out: &mut String) -> Result<()> {
        let type_name = self.type_name();
        match self {
            Measure::Label(s) | Measure::Text(s) | Measure::Identifier(s) => {
                Typed { type_name, value: s.as_str() }.write_step(out)
            }
            Measure::Boolean(b) => Typed { type_name, value: *b }.write_step(out),
            Measure::Integer(i) => Typed { type_name, value: *i }.write_step(out),
            Measure::LengthMeasure(x)
            | Measure::PositiveLengthMeasure(x)
            | Measure::AreaMeasure(x)
            | Measure::RatioMeasure(x)
            | Measure::PlaneAngleMeasure(x) => Typed { type_name, value: *x }.write_step(out),
        }
    }
}

crate::entities! {
    IfcProject = "IFCPROJECT" {
        global_id: String, owner_history: Option<Id>, name: Option<String>, description: Option<String>,
        object_type: Option<String>, long_name: Option<String>, phase: Option<String>,
        representation_contexts: Option<Vec<Id>>, units_in_context: Option<Id>,
    }
    IfcSIUnit = "IFCSIUNIT" { dimensions: Derived, unit_type: Enum, prefix: Option<Enum>, name: Enum }
    IfcUnitAssignment = "IFCUNITASSIGNMENT" { units: Vec<Id> }
    IfcCartesianPoint = "IFCCARTESIANPOINT" { coordinates: Vec<f64> }
    IfcDirection = "IFCDIRECTION" { direction_ratios: Vec<f64> }
    IfcAxis2Placement3D = "IFCAXIS2PLACEMENT3D" { location: Id, axis: Option<Id>, ref_direction: Option<Id> }
    IfcGeometricRepresentationContext = "IFCGEOMETRICREPRESENTATIONCONTEXT" {
        context_identifier: Option<String>, context_type: Option<String>, coordinate_space_dimension: i64,
        precision: Option<f64>, world_coordinate_system: Id, true_north: Option<Id>,
    }
    /// The four attributes derived from the parent context are written `*`.
    IfcGeometricRepresentationSubContext = "IFCGEOMETRICREPRESENTATIONSUBCONTEXT" {
        context_identifier: Option<String>, context_type: Option<String>, coordinate_space_dimension: Derived,
        precision: Derived, world_coordinate_system: Derived, true_north: Derived, parent_context: Id,
        target_scale: Option<f64>, target_view: Enum, user_defined_target_view: Option<String>,
    }
    IfcProjectedCRS = "IFCPROJECTEDCRS" {
        name: String, description: Option<String>, geodetic_datum: Option<String>, vertical_datum: Option<String>,
        map_projection: Option<String>, map_zone: Option<String>, map_unit: Option<Id>,
    }
    IfcMapConversion = "IFCMAPCONVERSION" {
        source_crs: Id, target_crs: Id, eastings: f64, northings: f64, orthogonal_height: f64,
        x_axis_abscissa: Option<f64>, x_axis_ordinate: Option<f64>, scale: Option<f64>,
    }
    IfcSite = "IFCSITE" {
        global_id: String, owner_history: Option<Id>, name: Option<String>, description: Option<String>,
        object_type: Option<String>, object_placement: Option<Id>, representation: Option<Id>, long_name: Option<String>,
        composition_type: Option<Enum>, ref_latitude: Option<Vec<i64>>, ref_longitude: Option<Vec<i64>>,
        ref_elevation: Option<f64>, land_title_number: Option<String>, site_address: Option<Id>,
    }
    IfcBuilding = "IFCBUILDING" {
        global_id: String, owner_history: Option<Id>, name: Option<String>, description: Option<String>,
        object_type: Option<String>, object_placement: Option<Id>, representation: Option<Id>, long_name: Option<String>,
        composition_type: Option<Enum>, elevation_of_ref_height: Option<f64>, elevation_of_terrain: Option<f64>,
        building_address: Option<Id>,
    }
    IfcBuildingStorey = "IFCBUILDINGSTOREY" {
        global_id: String, owner_history: Option<Id>, name: Option<String>, description: Option<String>,
        object_type: Option<String>, object_placement: Option<Id>, representation: Option<Id>, long_name: Option<String>,
        composition_type: Option<Enum>, elevation: Option<f64>,
    }
    IfcLocalPlacement = "IFCLOCALPLACEMENT" { placement_rel_to: Option<Id>, relative_placement: Id }
    IfcRelAggregates = "IFCRELAGGREGATES" {
        global_id: String, owner_history: Option<Id>, name: Option<String>, description: Option<String>,
        relating_object: Id, related_objects: Vec<Id>,
    }
    IfcRelContainedInSpatialStructure = "IFCRELCONTAINEDINSPATIALSTRUCTURE" {
        global_id: String, owner_history: Option<Id>, name: Option<String>, description: Option<String>,
        related_elements: Vec<Id>, relating_structure: Id,
    }
    /// A girder segment (IFC4 has no GIRDER_SEGMENT type: USERDEFINED + ObjectType).
    IfcBeam = "IFCBEAM" {
        global_id: String, owner_history: Option<Id>, name: Option<String>, description: Option<String>,
        object_type: Option<String>, object_placement: Option<Id>, representation: Option<Id>, tag: Option<String>,
        predefined_type: Option<Enum>,
    }
    /// A pier column.
    IfcColumn = "IFCCOLUMN" {
        global_id: String, owner_history: Option<Id>, name: Option<String>, description: Option<String>,
        object_type: Option<String>, object_placement: Option<Id>, representation: Option<Id>, tag: Option<String>,
        predefined_type: Option<Enum>,
    }
    /// A foundation.
    IfcFooting = "IFCFOOTING" {
        global_id: String, owner_history: Option<Id>, name: Option<String>, description: Option<String>,
        object_type: Option<String>, object_placement: Option<Id>, representation: Option<Id>, tag: Option<String>,
        predefined_type: Option<Enum>,
    }
    /// An element of no other class.
    IfcBuildingElementProxy = "IFCBUILDINGELEMENTPROXY" {
        global_id: String, owner_history: Option<Id>, name: Option<String>, description: Option<String>,
        object_type: Option<String>, object_placement: Option<Id>, representation: Option<Id>, tag: Option<String>,
        predefined_type: Option<Enum>,
    }
    /// The terrain (TERRAIN).
    IfcGeographicElement = "IFCGEOGRAPHICELEMENT" {
        global_id: String, owner_history: Option<Id>, name: Option<String>, description: Option<String>,
        object_type: Option<String>, object_placement: Option<Id>, representation: Option<Id>, tag: Option<String>,
        predefined_type: Option<Enum>,
    }
    IfcProductDefinitionShape = "IFCPRODUCTDEFINITIONSHAPE" { name: Option<String>, description: Option<String>, representations: Vec<Id> }
    IfcShapeRepresentation = "IFCSHAPEREPRESENTATION" {
        context_of_items: Id, representation_identifier: Option<String>, representation_type: Option<String>, items: Vec<Id>,
    }
    IfcCartesianPointList3D = "IFCCARTESIANPOINTLIST3D" { coord_list: Vec<[f64; 3]> }
    /// 1-based vertex indices, counter-clockwise seen from outside.
    IfcTriangulatedFaceSet = "IFCTRIANGULATEDFACESET" {
        coordinates: Id, normals: Option<Vec<[f64; 3]>>, closed: Option<bool>, coord_index: Vec<[u32; 3]>, pn_index: Option<Vec<u32>>,
    }
    IfcCircleProfileDef = "IFCCIRCLEPROFILEDEF" { profile_type: Enum, profile_name: Option<String>, position: Option<Id>, radius: f64 }
    IfcExtrudedAreaSolid = "IFCEXTRUDEDAREASOLID" { swept_area: Id, position: Option<Id>, extruded_direction: Id, depth: f64 }
    IfcPropertySet = "IFCPROPERTYSET" {
        global_id: String, owner_history: Option<Id>, name: Option<String>, description: Option<String>, has_properties: Vec<Id>,
    }
    IfcPropertySingleValue = "IFCPROPERTYSINGLEVALUE" { name: String, description: Option<String>, nominal_value: Option<Measure>, unit: Option<Id> }
    IfcPropertyEnumeration = "IFCPROPERTYENUMERATION" { name: String, enumeration_values: Vec<Measure>, unit: Option<Id> }
    IfcPropertyEnumeratedValue = "IFCPROPERTYENUMERATEDVALUE" {
        name: String, description: Option<String>, enumeration_values: Option<Vec<Measure>>, enumeration_reference: Option<Id>,
    }
    IfcRelDefinesByProperties = "IFCRELDEFINESBYPROPERTIES" {
        global_id: String, owner_history: Option<Id>, name: Option<String>, description: Option<String>,
        related_objects: Vec<Id>, relating_property_definition: Id,
    }
    IfcElementQuantity = "IFCELEMENTQUANTITY" {
        global_id: String, owner_history: Option<Id>, name: Option<String>, description: Option<String>,
        method_of_measurement: Option<String>, quantities: Vec<Id>,
    }
    IfcQuantityLength = "IFCQUANTITYLENGTH" { name: String, description: Option<String>, unit: Option<Id>, length_value: f64, formula: Option<String> }
    IfcQuantityArea = "IFCQUANTITYAREA" { name: String, description: Option<String>, unit: Option<Id>, area_value: f64, formula: Option<String> }
    IfcQuantityVolume = "IFCQUANTITYVOLUME" { name: String, description: Option<String>, unit: Option<Id>, volume_value: f64, formula: Option<String> }
    IfcMaterial = "IFCMATERIAL" { name: String, description: Option<String>, category: Option<String> }
    IfcRelAssociatesMaterial = "IFCRELASSOCIATESMATERIAL" {
        global_id: String, owner_history: Option<Id>, name: Option<String>, description: Option<String>,
        related_objects: Vec<Id>, relating_material: Id,
    }
    // Presentation (IFC4 and IFC4X3_ADD2 alike; attribute orders from both schemas compiled into IfcOpenShell
    // 0.9, `declaration_by_name(..).all_attributes()`).
    /// Components 0..1, display (sRGB) values as CAD colours are given.
    IfcColourRgb = "IFCCOLOURRGB" { name: Option<String>, red: f64, green: f64, blue: f64 }
    /// The shading most viewers read (web-ifc, IfcOpenShell, Revit): SurfaceColour, Transparency (0 = opaque),
    /// the optional colours unset, ReflectanceMethod.
    IfcSurfaceStyleRendering = "IFCSURFACESTYLERENDERING" {
        surface_colour: Id, transparency: Option<f64>, diffuse_colour: Option<Id>, transmission_colour: Option<Id>,
        diffuse_transmission_colour: Option<Id>, reflection_colour: Option<Id>, specular_colour: Option<Id>,
        specular_highlight: Option<Id>, reflectance_method: Enum,
    }
    /// Side: POSITIVE (outside of a closed solid) or BOTH (an open surface); Styles: its shading.
    IfcSurfaceStyle = "IFCSURFACESTYLE" { name: Option<String>, side: Enum, styles: Vec<Id> }
    /// Item unset when the style is a material's (inside an IfcStyledRepresentation).
    IfcStyledItem = "IFCSTYLEDITEM" { item: Option<Id>, styles: Vec<Id>, name: Option<String> }
    IfcStyledRepresentation = "IFCSTYLEDREPRESENTATION" {
        context_of_items: Id, representation_identifier: Option<String>, representation_type: Option<String>, items: Vec<Id>,
    }
    IfcMaterialDefinitionRepresentation = "IFCMATERIALDEFINITIONREPRESENTATION" {
        name: Option<String>, description: Option<String>, representations: Vec<Id>, represented_material: Id,
    }
}

/// A value of IfcCurveMeasureSelect / a length written with its type (`IFCLENGTHMEASURE(12.5)`).
pub fn length_measure(value: f64) -> Typed<f64> {
    Typed { type_name: "IFCLENGTHMEASURE", value }
}

// IFC4X3_ADD2 only, or where 4.3 adds an attribute (checked against the IFC4X3_ADD2 schema compiled into
// IfcOpenShell 0.9: `ifcopenshell_wrapper.schema_by_name("IFC4X3_ADD2").declaration_by_name(..)`).
crate::entities! {
    /// 4.3 adds TagList to the point lists.
    IfcCartesianPointList3DX3 = "IFCCARTESIANPOINTLIST3D" { coord_list: Vec<[f64; 3]>, tag_list: Option<Vec<String>> }
    IfcBridge = "IFCBRIDGE" {
        global_id: String, owner_history: Option<Id>, name: Option<String>, description: Option<String>,
        object_type: Option<String>, object_placement: Option<Id>, representation: Option<Id>, long_name: Option<String>,
        composition_type: Option<Enum>, predefined_type: Option<Enum>,
    }
    /// An IfcFacilityPart: UsageType is mandatory.
    IfcBridgePart = "IFCBRIDGEPART" {
        global_id: String, owner_history: Option<Id>, name: Option<String>, description: Option<String>,
        object_type: Option<String>, object_placement: Option<Id>, representation: Option<Id>, long_name: Option<String>,
        composition_type: Option<Enum>, usage_type: Enum, predefined_type: Option<Enum>,
    }
    /// Terrain TIN: Closed must be .F.; one flag per triangle (0 = no breaklines).
    IfcTriangulatedIrregularNetwork = "IFCTRIANGULATEDIRREGULARNETWORK" {
        coordinates: Id, normals: Option<Vec<[f64; 3]>>, closed: Option<bool>, coord_index: Vec<[u32; 3]>, pn_index: Option<Vec<u32>>, flags: Vec<i64>,
    }
    IfcAlignment = "IFCALIGNMENT" {
        global_id: String, owner_history: Option<Id>, name: Option<String>, description: Option<String>,
        object_type: Option<String>, object_placement: Option<Id>, representation: Option<Id>, predefined_type: Option<Enum>,
    }
    IfcAlignmentHorizontal = "IFCALIGNMENTHORIZONTAL" {
        global_id: String, owner_history: Option<Id>, name: Option<String>, description: Option<String>,
        object_type: Option<String>, object_placement: Option<Id>, representation: Option<Id>,
    }
    IfcAlignmentVertical = "IFCALIGNMENTVERTICAL" {
        global_id: String, owner_history: Option<Id>, name: Option<String>, description: Option<String>,
        object_type: Option<String>, object_placement: Option<Id>, representation: Option<Id>,
    }
    IfcAlignmentSegment = "IFCALIGNMENTSEGMENT" {
        global_id: String, owner_history: Option<Id>, name: Option<String>, description: Option<String>,
        object_type: Option<String>, object_placement: Option<Id>, representation: Option<Id>, design_parameters: Id,
    }
    /// StartDirection in the project plane-angle unit (radians).
    IfcAlignmentHorizontalSegment = "IFCALIGNMENTHORIZONTALSEGMENT" {
        start_tag: Option<String>, end_tag: Option<String>, start_point: Id, start_direction: f64,
        start_radius_of_curvature: f64, end_radius_of_curvature: f64, segment_length: f64,
        gravity_center_line_height: Option<f64>, predefined_type: Enum,
    }
    IfcAlignmentVerticalSegment = "IFCALIGNMENTVERTICALSEGMENT" {
        start_tag: Option<String>, end_tag: Option<String>, start_dist_along: f64, horizontal_length: f64,
        start_height: f64, start_gradient: f64, end_gradient: f64, radius_of_curvature: Option<f64>, predefined_type: Enum,
    }
    IfcRelNests = "IFCRELNESTS" {
        global_id: String, owner_history: Option<Id>, name: Option<String>, description: Option<String>,
        relating_object: Id, related_objects: Vec<Id>,
    }
    IfcRelReferencedInSpatialStructure = "IFCRELREFERENCEDINSPATIALSTRUCTURE" {
        global_id: String, owner_history: Option<Id>, name: Option<String>, description: Option<String>,
        related_elements: Vec<Id>, relating_structure: Id,
    }
    IfcAxis2Placement2D = "IFCAXIS2PLACEMENT2D" { location: Id, ref_direction: Option<Id> }
    IfcVector = "IFCVECTOR" { orientation: Id, magnitude: f64 }
    IfcLine = "IFCLINE" { pnt: Id, dir: Id }
    /// Position is an IfcAxis2Placement (2D here: the parent curve of a circular alignment segment).
    IfcCircle = "IFCCIRCLE" { position: Id, radius: f64 }
    IfcCurveSegment = "IFCCURVESEGMENT" { transition: Enum, placement: Id, segment_start: Typed<f64>, segment_length: Typed<f64>, parent_curve: Id }
    IfcCompositeCurve = "IFCCOMPOSITECURVE" { segments: Vec<Id>, self_intersect: bool }
    IfcGradientCurve = "IFCGRADIENTCURVE" { segments: Vec<Id>, self_intersect: bool, base_curve: Id, end_point: Option<Id> }
}
