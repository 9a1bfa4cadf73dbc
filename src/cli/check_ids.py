# Runs by `asbuilt check-ids`: checks an IFC file against an IDS file with ifctester and prints one JSON object.
# A specification whose ifcVersion does not list the model's schema does not apply (IDS 1.0); ifctester 0.9
# computes that (is_ifc_version) but still fails the specification, so it is reported as not applicable here.
import json
import sys

import ifcopenshell
from ifctester import ids

specs = ids.open(sys.argv[2], validate=True)
model = ifcopenshell.open(sys.argv[1])
specs.validate(model)
out = {"schema": model.schema_identifier, "ids": specs.info.get("title", ""), "specifications": []}
for s in specs.specifications:
    applies = bool(getattr(s, "is_ifc_version", True))
    failed = []
    for r in s.requirements if applies else []:
        if r.failures:
            failed.append({"requirement": r.to_string("requirement"), "failures": len(r.failures),
                           "first": str(r.failures[0].get("reason", "")) if isinstance(r.failures[0], dict) else str(r.failures[0])})
    out["specifications"].append({
        "name": s.name, "ifc_versions": list(s.ifcVersion), "applies": applies,
        "status": bool(s.status) if applies else None, "applicable_elements": len(s.applicable_entities),
        "min_occurs": s.minOccurs, "failed_requirements": failed,
    })
print(json.dumps(out))
