"""Writes templates/ids/asbuilt-bridge.ids: what an as-built bridge delivery from asbuilt guarantees, as IDS 1.0.

Run with the test environment (ifctester 0.9.0): `.venv/bin/python scripts/make_ids.py`. The file is committed;
tests/python/test_ids.py checks it is valid IDS 1.0 and that asbuilt's IFC4 and IFC4X3 outputs pass it.
"""
import pathlib
import sys

from ifctester import ids

BOTH = ["IFC4", "IFC4X3_ADD2"]
OUT = pathlib.Path(__file__).resolve().parents[1] / "templates" / "ids" / "asbuilt-bridge.ids"


def rng(lo=None, hi=None, base="double"):
    options = {}
    if lo is not None:
        options["minInclusive"] = lo
    if hi is not None:
        options["maxInclusive"] = hi
    return ids.Restriction(options=options, base=base)


def spec(doc, name, description, versions, applicability, requirements, min_occurs=1):
    s = ids.Specification(name=name, description=description, minOccurs=min_occurs, maxOccurs="unbounded", ifcVersion=versions)
    s.applicability.extend(applicability)
    s.requirements.extend(requirements)
    doc.specifications.append(s)


def fit(extra=()):
    return [
        ids.Property(propertySet="Asbuilt_Fit", baseName="FitMethod", dataType="IFCTEXT", instructions="The fitter and its parameters"),
        ids.Property(propertySet="Asbuilt_Fit", baseName="SourceFiles", dataType="IFCTEXT"),
        ids.Property(propertySet="Asbuilt_Fit", baseName="PointsUsed", dataType="IFCINTEGER", value=rng(0, base="integer")),
        ids.Property(propertySet="Asbuilt_Fit", baseName="ResidualRms", dataType="IFCLENGTHMEASURE", value=rng(0.0, 0.1), instructions="RMS of the scan points about their fitted faces, m (under 0.1 m for any usable fit)"),
        *extra,
    ]


def structural(entity, common, qto, predefined=None, part=None, versions=BOTH, object_type=None):
    reqs = [
        ids.Property(propertySet=common, baseName="Status", dataType="IFCLABEL", value="EXISTING"),
        ids.Property(propertySet=common, baseName="LoadBearing", dataType="IFCBOOLEAN", value="TRUE"),
        ids.Property(propertySet=qto, baseName="NetVolume", dataType="IFCVOLUMEMEASURE", value=rng(0.0)),
        ids.Property(propertySet=qto, baseName="GrossSurfaceArea", dataType="IFCAREAMEASURE", value=rng(0.0)),
        ids.Material(value="Concrete"),
        ids.Attribute(name="Name"),
        ids.Attribute(name="Tag"),
    ]
    if object_type:
        reqs.append(ids.Attribute(name="ObjectType", value=object_type))
    if part:
        reqs.append(ids.PartOf(name="IFCBRIDGEPART", predefinedType=part, relation="IFCRELCONTAINEDINSPATIALSTRUCTURE"))
    reqs += fit([
        ids.Property(propertySet="Asbuilt_Fit", baseName="InferredVertexShare", dataType="IFCRATIOMEASURE", value=rng(0.0, 1.0)),
        ids.Property(propertySet="Asbuilt_Fit", baseName="SlicesUsed", dataType="IFCINTEGER", value=rng(1, base="integer")),
    ])
    return [ids.Entity(name=entity, predefinedType=predefined)], reqs


def build():
    doc = ids.Ids(
        title="asbuilt as-built bridge delivery",
        description="What a bridge model written by asbuilt (from terrestrial laser scans) guarantees: classes with predefined types, "
        "Pset_*Common, Qto_*BaseQuantities, material, the fit quality and, where inspected, the deviation from the scan; georeferencing.",
        author="asbuilt@example.org",
        version="1.0",
        purpose="As-built documentation of an existing bridge",
        milestone="As built",
    )
    # IFC4 has no girder segment / pier stem types: USERDEFINED + ObjectType, and COLUMN.
    spec(doc, "Girder segments (IFC4)", "Box-girder segments as IfcBeam USERDEFINED 'GIRDER_SEGMENT'", ["IFC4"],
         *structural("IFCBEAM", "Pset_BeamCommon", "Qto_BeamBaseQuantities", predefined="USERDEFINED", object_type="GIRDER_SEGMENT", versions=["IFC4"]))
    spec(doc, "Girder segments (IFC4X3)", "Box-girder segments as IfcBeam GIRDER_SEGMENT in the superstructure", ["IFC4X3_ADD2"],
         *structural("IFCBEAM", "Pset_BeamCommon", "Qto_BeamBaseQuantities", predefined="GIRDER_SEGMENT", part="SUPERSTRUCTURE"))
    spec(doc, "Piers (IFC4)", "Pier columns as IfcColumn COLUMN", ["IFC4"],
         *structural("IFCCOLUMN", "Pset_ColumnCommon", "Qto_ColumnBaseQuantities", predefined="COLUMN"))
    spec(doc, "Piers (IFC4X3)", "Pier stems as IfcColumn PIERSTEM, each in its PIER part of the substructure", ["IFC4X3_ADD2"],
         *structural("IFCCOLUMN", "Pset_ColumnCommon", "Qto_ColumnBaseQuantities", predefined="PIERSTEM", part="PIER"))
    app, reqs = structural("IFCFOOTING", "Pset_FootingCommon", "Qto_FootingBaseQuantities", predefined="PAD_FOOTING")
    reqs = [r for r in reqs if not (isinstance(r, ids.Property) and r.baseName == "GrossSurfaceArea")]
    reqs.append(ids.Property(propertySet="Qto_FootingBaseQuantities", baseName="Width", dataType="IFCLENGTHMEASURE", value=rng(0.0)))
    spec(doc, "Foundations", "Cylindrical pier foundations as IfcFooting PAD_FOOTING", BOTH, app, reqs, min_occurs=0)
    spec(doc, "Foundation part (IFC4X3)", "Footings contained in the FOUNDATION part of the bridge", ["IFC4X3_ADD2"],
         [ids.Entity(name="IFCFOOTING")],
         [ids.PartOf(name="IFCBRIDGEPART", predefinedType="FOUNDATION", relation="IFCRELCONTAINEDINSPATIALSTRUCTURE")], min_occurs=0)
    spec(doc, "Terrain", "The terrain TIN as IfcGeographicElement TERRAIN contained in the site", BOTH,
         [ids.Entity(name="IFCGEOGRAPHICELEMENT", predefinedType="TERRAIN")],
         [ids.PartOf(name="IFCSITE", relation="IFCRELCONTAINEDINSPATIALSTRUCTURE"),
          *fit([ids.Property(propertySet="Asbuilt_Fit", baseName="SurfaceArea", dataType="IFCAREAMEASURE", value=rng(0.0)),
                ids.Property(propertySet="Asbuilt_Fit", baseName="FilledTriangleShare", dataType="IFCRATIOMEASURE", value=rng(0.0, 1.0))])],
         min_occurs=0)
    vertical = ids.Restriction(options={"enumeration": ["SUPERSTRUCTURE", "SUBSTRUCTURE", "FOUNDATION"]})
    spec(doc, "Bridge (IFC4X3)", "One IfcBridge divided vertically into superstructure, substructure and foundation parts", ["IFC4X3_ADD2"],
         [ids.Entity(name="IFCBRIDGEPART", predefinedType=vertical)],
         [ids.PartOf(name="IFCBRIDGE", relation="IFCRELAGGREGATES"), ids.Attribute(name="UsageType", value="VERTICAL"), ids.Attribute(name="Name")])
    spec(doc, "Pier parts (IFC4X3)", "One PIER part per pier, a longitudinal division of the substructure", ["IFC4X3_ADD2"],
         [ids.Entity(name="IFCBRIDGEPART", predefinedType="PIER")],
         [ids.PartOf(name="IFCBRIDGEPART", predefinedType="SUBSTRUCTURE", relation="IFCRELAGGREGATES"), ids.Attribute(name="UsageType", value="LONGITUDINAL"), ids.Attribute(name="Name")],
         min_occurs=0)
    spec(doc, "Girder alignment (IFC4X3)", "The girder axis as an IfcAlignment", ["IFC4X3_ADD2"],
         [ids.Entity(name="IFCALIGNMENT")], [ids.Attribute(name="Name"), ids.Attribute(name="Representation")])
    deviation = [
        ids.Property(propertySet="Asbuilt_Deviation", baseName="ToleranceClass", dataType="IFCLABEL"),
        ids.Property(propertySet="Asbuilt_Deviation", baseName="Tolerance", dataType="IFCLENGTHMEASURE", value=rng(0.0, 1.0)),
        ids.Property(propertySet="Asbuilt_Deviation", baseName="PointsCompared", dataType="IFCINTEGER", value=rng(0, base="integer")),
        ids.Property(propertySet="Asbuilt_Deviation", baseName="RmsDeviation", dataType="IFCLENGTHMEASURE", value=rng(0.0)),
        *[ids.Property(propertySet="Asbuilt_Deviation", baseName=n, dataType="IFCRATIOMEASURE", value=rng(0.0, 1.0)) for n in ["InToleranceShare", "OverToleranceShare", "UnderToleranceShare"]],
        *[ids.Property(propertySet="Asbuilt_Deviation", baseName=n, dataType="IFCLENGTHMEASURE") for n in ["MeanDeviation", "StdDevDeviation", "MinDeviation", "MaxDeviation"]],
    ]
    spec(doc, "Deviation results", "Elements compared with the scan (asbuilt run / inspect) carry their deviation statistics", BOTH,
         [ids.Property(propertySet="Asbuilt_Deviation", baseName="PointsCompared")], deviation, min_occurs=0)
    spec(doc, "Project and georeferencing", "The project names its CRS; its context maps to a projected CRS (IfcMapConversion)", BOTH,
         [ids.Entity(name="IFCPROJECT")],
         [ids.Attribute(name="Name"),
          ids.Property(propertySet="Asbuilt_Project", baseName="CoordinateReferenceSystem", dataType="IFCLABEL", value=ids.Restriction(options={"pattern": "EPSG:[0-9]+|unknown"})),
          ids.Property(propertySet="Asbuilt_Project", baseName="ToolVersion", dataType="IFCLABEL")])
    spec(doc, "Map conversion", "IfcMapConversion with eastings, northings, height and the grid rotation", BOTH,
         [ids.Entity(name="IFCMAPCONVERSION")],
         [ids.Attribute(name=n) for n in ["SourceCRS", "TargetCRS", "Eastings", "Northings", "OrthogonalHeight", "XAxisAbscissa", "XAxisOrdinate"]])
    return doc


if __name__ == "__main__":
    out = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else OUT
    build().to_xml(str(out))
    ids.open(str(out), validate=True)
    print(f"wrote {out}")
