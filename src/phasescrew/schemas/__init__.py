"""The JSON report formats: their schema ids and their JSON Schemas (draft 2020-12), shipped as package data.

Every JSON file phasescrew writes carries ``"schema": <id>``; the schema of
each id is ``<name>.schema.json`` in this package (:func:`schema`).
"""

from __future__ import annotations

import functools
import importlib.resources
import json

__all__ = ["VALIDATE", "VALIDATE_INDEX", "PAPER", "BENCH", "CONFORMANCE", "UPSTREAM", "schema", "check",
           "SCHEMA_FILES"]

VALIDATE = "phasescrew.validate/1"
VALIDATE_INDEX = "phasescrew.validate-index/1"
PAPER = "phasescrew.paper/1"
BENCH = "phasescrew.bench/2"
CONFORMANCE = "phasescrew.conformance/1"
UPSTREAM = "phasescrew.upstream/1"

#: Schema id -> the file of its JSON Schema in this package.
SCHEMA_FILES = {
    VALIDATE: "validate.schema.json",
    VALIDATE_INDEX: "validate-index.schema.json",
    PAPER: "paper.schema.json",
    BENCH: "bench.schema.json",
    CONFORMANCE: "conformance.schema.json",
    UPSTREAM: "upstream.schema.json",
}


@functools.lru_cache(maxsize=None)
def schema(schema_id: str) -> dict:
    """The JSON Schema (a dict) of the report format ``schema_id``."""
    try:
        name = SCHEMA_FILES[schema_id]
    except KeyError:
        raise KeyError(f"no JSON Schema for {schema_id!r}; known: {', '.join(SCHEMA_FILES)}") from None
    return json.loads(importlib.resources.files(__name__).joinpath(name).read_text(encoding="utf-8"))


def check(document: dict) -> None:
    """Validate a report against the JSON Schema its ``"schema"`` field names (needs ``jsonschema``).

    Raises ``jsonschema.ValidationError`` when it does not conform, ``KeyError``
    for an unknown or missing schema id.
    """
    import jsonschema
    jsonschema.validate(document, schema(document["schema"]), cls=jsonschema.Draft202012Validator)
