"""A tiny JSON Schema checker: the keywords geoml_math/schema/report-1.json uses.

``jsonschema`` is not a dependency; this checks ``type``, ``properties``,
``required``, ``additionalProperties``, ``items``, ``minItems``,
``maxItems``, ``enum``, ``const``, ``minimum``, ``anyOf`` and local
``$ref`` (``#/$defs/...``), and fails on any other keyword, so the schema
cannot grow a rule this checker would silently skip.
"""

from __future__ import annotations

import json
from importlib import resources

_TYPES = {
    "object": dict,
    "array": list,
    "string": str,
    "boolean": bool,
    "null": type(None),
}
_NOTES = {"$schema", "$id", "$defs", "title", "description"}
_RULES = {
    "type",
    "properties",
    "required",
    "additionalProperties",
    "items",
    "minItems",
    "maxItems",
    "enum",
    "const",
    "minimum",
    "anyOf",
    "$ref",
}


def load_schema(version: int = 1) -> dict:
    """The schema shipped with the package."""
    text = resources.files("geoml_math").joinpath(f"schema/report-{version}.json")
    return json.loads(text.read_text(encoding="utf-8"))


def _is(value, name: str) -> bool:
    if name == "integer":
        return isinstance(value, int) and not isinstance(value, bool)
    if name == "number":
        return isinstance(value, int | float) and not isinstance(value, bool)
    return isinstance(value, _TYPES[name])


def check_schema(value, schema: dict, root: dict, where: str = "$") -> None:
    """Raise AssertionError naming the first place ``value`` breaks ``schema``."""
    unknown = set(schema) - _NOTES - _RULES
    assert not unknown, f"{where}: keywords this checker does not know: {unknown}"
    if "$ref" in schema:
        ref = schema["$ref"]
        assert ref.startswith("#/$defs/"), f"{where}: only local refs: {ref}"
        check_schema(value, root["$defs"][ref.split("/")[-1]], root, where)
    if "anyOf" in schema:
        errors = []
        for option in schema["anyOf"]:
            try:
                check_schema(value, option, root, where)
                break
            except AssertionError as exc:
                errors.append(str(exc))
        else:
            raise AssertionError(f"{where}: matches none of anyOf: {errors}")
    if "type" in schema:
        names = schema["type"] if isinstance(schema["type"], list) else [schema["type"]]
        assert any(_is(value, n) for n in names), f"{where}: {value!r} not {names}"
    if "const" in schema:
        assert value == schema["const"], f"{where}: {value!r} != {schema['const']!r}"
    if "enum" in schema:
        assert value in schema["enum"], f"{where}: {value!r} not in {schema['enum']}"
    if "minimum" in schema and _is(value, "number"):
        assert value >= schema["minimum"], f"{where}: {value} < {schema['minimum']}"
    if isinstance(value, dict):
        _check_object(value, schema, root, where)
    if isinstance(value, list):
        assert len(value) >= schema.get("minItems", 0), f"{where}: too few items"
        assert len(value) <= schema.get("maxItems", len(value)), f"{where}: too many"
        if "items" in schema:
            for i, item in enumerate(value):
                check_schema(item, schema["items"], root, f"{where}[{i}]")


def _check_object(value: dict, schema: dict, root: dict, where: str) -> None:
    props = schema.get("properties", {})
    missing = [k for k in schema.get("required", []) if k not in value]
    assert not missing, f"{where}: missing {missing}"
    extra = schema.get("additionalProperties", True)
    for key, item in value.items():
        if key in props:
            check_schema(item, props[key], root, f"{where}.{key}")
        elif extra is False:
            raise AssertionError(f"{where}: {key!r} is not in the schema")
        elif isinstance(extra, dict):
            check_schema(item, extra, root, f"{where}.{key}")
