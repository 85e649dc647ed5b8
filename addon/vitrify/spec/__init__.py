"""The specification of an element: the schema of every key (type, default, unit,
range), validation with errors that name the key, TOML in and out (``schema``), and
the presets (``presets``)."""

from .schema import (SCHEMA, Field, SpecError, default_spec, describe_range, fields, load, parse,
                     resolve_paths, to_toml, toml_value, validate)

__all__ = ["SCHEMA", "Field", "SpecError", "default_spec", "describe_range", "fields", "load", "parse",
           "resolve_paths", "to_toml", "toml_value", "validate"]
