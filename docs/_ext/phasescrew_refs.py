"""Sphinx extension: a cross-reference to a phasescrew object that exists but has no page of its own (a private
helper, a lower-layer module the reference does not document) is shown as code without a link; a reference to
a name that does not exist stays a warning, which ``-W -n`` makes an error. So a renamed or removed module,
function or class named in a docstring fails the docs build, and the reference pages need not document every
internal module.
"""

from __future__ import annotations

import importlib


def _exists(dotted: str) -> bool:
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except Exception:  # noqa: BLE001 - not a module (or not importable): try a shorter prefix
            continue
        for p in parts[i:]:
            fields = getattr(obj, "__dataclass_fields__", {})
            if p in fields:                          # a dataclass field without a default: not a class attribute
                return p == parts[-1]
            try:
                obj = getattr(obj, p)
            except AttributeError:
                return False
        return True
    return False


def _candidates(target: str, module: str | None, cls: str | None) -> list[str]:
    target = target.lstrip("~")
    if target.startswith("."):
        return [f"{module}{target}"] + ([f"{module.rsplit('.', 1)[0]}{target}"] if module else [])
    out = [target]
    if module:
        if cls:
            out.append(f"{module}.{cls}.{target}")
        out.append(f"{module}.{target}")
        parent = module
        while "." in parent:                        # names relative to a parent package
            parent = parent.rsplit(".", 1)[0]
            out.append(f"{parent}.{target}")
    out.append(f"phasescrew.{target}")
    return out


def _missing_reference(app, env, node, contnode):
    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "")
    module, cls = node.get("py:module"), node.get("py:class")
    candidates = _candidates(target, module, cls)
    # Where the docstring really lives ("docstring of phasescrew.model.chain.build_chain", documented as
    # phasescrew.build_chain): names relative to its own module too.
    source = str(node.source or "")
    if "docstring of " in source:
        owner = source.split("docstring of ", 1)[1].split(":")[0].strip()
        while "." in owner:
            owner = owner.rsplit(".", 1)[0]
            candidates.append(f"{owner}.{target.lstrip('~')}")
    if not (module or "").startswith("phasescrew") and not target.startswith("phasescrew") \
            and "phasescrew" not in source:
        return None
    if any(c.startswith("phasescrew") and _exists(c) for c in candidates):
        return contnode
    return None


def setup(app):
    app.connect("missing-reference", _missing_reference)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
