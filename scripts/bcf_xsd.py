"""Writes schemas/bcf/{3.0,2.1}/*.xsd from the xsdata bindings that bcf-client 0.9.0 generated from the
buildingSMART BCF-XML schemas (the official XSDs are not redistributed in any pinned package; see
schemas/bcf/README.md). Every element keeps the binding's order, occurrence, type and restriction (length,
pattern, min length, white space, enumeration), corrected by REQUIRED / NORMALIZED where the comparison with
the official schemas (schemas/bcf/README.md) found the bindings lose an occurrence or an xs:normalizedString
base, so a file valid here has the structure the official schema requires. Run with the test environment: `.venv/bin/python scripts/bcf_xsd.py`; a test keeps them current.
"""
import dataclasses
import enum
import pathlib
import sys
import typing
from xml.sax.saxutils import quoteattr

from xsdata.models.datatype import XmlDateTime

OUT = pathlib.Path(__file__).resolve().parents[1] / "schemas" / "bcf"
ROOTS = {
    "3.0": {"markup": ("bcf.v3.model.markup", "Markup"), "visinfo": ("bcf.v3.model.visinfo", "VisualizationInfo"),
            "version": ("bcf.v3.model.version", "Version"), "extensions": ("bcf.v3.model.extensions", "Extensions")},
    "2.1": {"markup": ("bcf.v2.model.markup", "Markup"), "visinfo": ("bcf.v2.model.visinfo", "VisualizationInfo"),
            "version": ("bcf.v2.model.version", "Version")},
}
SIMPLE = {str: "xs:string", float: "xs:double", int: "xs:int", bool: "xs:boolean", XmlDateTime: "xs:dateTime"}

# Where the bindings lose what the buildingSMART schemas state (compared in schemas/bcf/README.md):
# (type, child) that the official schema requires but the binding leaves optional, and simple types whose
# official base is xs:normalizedString (xsdata maps it to str).
REQUIRED = {
    ("3.0", "extensions"): {("Extensions", n) for n in ["TopicTypes", "TopicStatuses", "Priorities", "TopicLabels", "Users", "SnippetTypes", "Stages"]},
    ("2.1", "markup"): {("TopicDocumentReference", "Guid")},
}
NORMALIZED = {
    # shared-types.xsd IfcGuid; 2.1 visinfo's IfcGuid and Color attributes.
    ("3.0", "markup"): {"IfcGuid"}, ("3.0", "visinfo"): {"IfcGuid"}, ("2.1", "visinfo"): {"IfcGuid", "Color"},
}


def unwrap(t):
    """(base type, is list) of an annotation."""
    is_list = False
    while True:
        origin = typing.get_origin(t)
        if origin is typing.Union:
            t = next(a for a in typing.get_args(t) if a is not type(None))
        elif origin in (list, tuple):
            is_list, t = True, typing.get_args(t)[0]
        else:
            return t, is_list


class Writer:
    def __init__(self, required=(), normalized=()):
        self.types, self.order = {}, []
        self.required, self.normalized = set(required), set(normalized)

    def simple(self, t, meta, name=""):
        facets = []
        for key, facet in [("length", "length"), ("min_length", "minLength"), ("max_length", "maxLength"), ("pattern", "pattern"),
                           ("white_space", "whiteSpace"), ("min_inclusive", "minInclusive"), ("max_inclusive", "maxInclusive")]:
            if key in meta:
                facets.append(f'<xs:{facet} value={quoteattr(str(meta[key]))}/>')
        if isinstance(t, type) and issubclass(t, enum.Enum):
            base = "xs:string"
            facets += [f"<xs:enumeration value={quoteattr(str(m.value))}/>" for m in t]
        else:
            base = SIMPLE[t]
        # IfcGuid: the 22-character restriction wherever it appears (attributes of any name).
        kind = "IfcGuid" if meta.get("length") == 22 else name
        if base == "xs:string" and kind in self.normalized:
            base = "xs:normalizedString"
        if not facets:
            return f'type="{base}"', ""
        return "", f'<xs:simpleType><xs:restriction base="{base}">{"".join(facets)}</xs:restriction></xs:simpleType>'

    def complex(self, cls):
        if cls.__name__ in self.types:
            return cls.__name__
        self.types[cls.__name__] = None
        hints = typing.get_type_hints(cls)
        elements, attributes, text = [], [], None
        for f in dataclasses.fields(cls):
            meta = dict(f.metadata)
            kind = meta.get("type", "Element")
            t, is_list = unwrap(hints[f.name])
            name = meta.get("name", f.name)
            optional = not meta.get("required") and (f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING)
            optional = optional and (cls.__name__, name) not in self.required
            if kind == "Attribute":
                ref, inline = self.simple(t, meta, name)
                use = "" if optional else ' use="required"'
                default = f' default="{str(f.default).lower()}"' if isinstance(f.default, bool) else ""
                attributes.append(f'<xs:attribute name="{name}" {ref}{use}{default}>{inline}</xs:attribute>' if inline else f'<xs:attribute name="{name}" {ref}{use}{default}/>')
            elif kind == "Text" or (kind == "Element" and name == "value" and "name" not in meta):
                text = self.simple(t, meta)
            else:
                occurs = ' minOccurs="0"' if optional or is_list and meta.get("min_occurs", 1) == 0 else ""
                if is_list:
                    occurs = f' minOccurs="{meta.get("min_occurs", 0)}" maxOccurs="{meta.get("max_occurs", "unbounded")}"'
                if dataclasses.is_dataclass(t):
                    elements.append(f'<xs:element name="{name}" type="{self.complex(t)}"{occurs}/>')
                else:
                    ref, inline = self.simple(t, meta, name)
                    elements.append(f'<xs:element name="{name}" {ref}{occurs}>{inline}</xs:element>' if inline else f'<xs:element name="{name}" {ref}{occurs}/>')
        if text is not None:
            ref, inline = text
            body = f'<xs:simpleContent><xs:extension base="{ref.split(chr(34))[1] if ref else "xs:string"}">{"".join(attributes)}</xs:extension></xs:simpleContent>'
        else:
            body = (f'<xs:sequence>{"".join(elements)}</xs:sequence>' if elements else "") + "".join(attributes)
        self.types[cls.__name__] = f'<xs:complexType name="{cls.__name__}">{body}</xs:complexType>'
        self.order.append(cls.__name__)
        return cls.__name__


def schema(module, root, version="", file=""):
    mod = __import__(module, fromlist=[root])
    cls = getattr(mod, root)
    w = Writer(REQUIRED.get((version, file), ()), NORMALIZED.get((version, file), ()))
    name = getattr(getattr(cls, "Meta", None), "name", root)
    top = w.complex(cls)
    body = "\n  ".join(w.types[n] for n in w.order)
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<!-- BCF {module.split(".")[1]} {name}: generated by scripts/bcf_xsd.py from the xsdata bindings in {module} (bcf-client 0.9.0). -->\n'
            f'<xs:schema xmlns:xs="http://www.w3.org/2001/XMLSchema" elementFormDefault="unqualified">\n  <xs:element name="{name}" type="{top}"/>\n  {body}\n</xs:schema>\n')


def main(out=OUT):
    for version, files in ROOTS.items():
        (out / version).mkdir(parents=True, exist_ok=True)
        for file, (module, root) in files.items():
            (out / version / f"{file}.xsd").write_text(schema(module, root, version, file))


if __name__ == "__main__":
    main(pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else OUT)
