"""Stored runs (simulations, optimisations) carry the model they were computed with.

"Run" here is a stored computation; a field recording checked against the model (also called a run, of a
field day) is ``toolkit.run_check``.

One place for how a model travels with a run in the store: its file text, source, name, hash
and parameter overrides as attributes, rebuilt on reading so any result can be reproduced.
"""

from __future__ import annotations

import json

from harvib.base.errors import HarvibError
from toolkit.model import Model, load_model_text


def model_attrs(model: Model) -> dict[str, str]:
    """Attributes that identify and rebuild ``model`` (file text plus overrides)."""
    return {
        "model_text": model.text,
        "model_source": model.source_path,
        "model_name": model.name,
        "model_sha256": model.sha256,
        "overrides_json": json.dumps(dict(model.overrides)),
    }


def model_from_attrs(attrs: dict, source: str) -> Model:
    """The model a stored run was computed with (``source``: where the run was read, for messages)."""
    try:
        model = load_model_text(str(attrs["model_text"]), source=str(attrs.get("model_source", source)))
        return model.with_params(json.loads(attrs["overrides_json"]))
    except KeyError as exc:
        raise HarvibError(f"{source}: the run lacks {exc.args[0]!r}; not a harvib run") from None


def read_run(path, kind: str, name: str | None = None) -> tuple[str, dict, dict]:
    """(name, arrays, attrs) of a run of ``kind`` in a store; ``name`` may be left out if there is one."""
    from ingest import Store

    store = Store(path, create=False)
    if name is None:
        names = store.list_runs(kind)
        if len(names) != 1:
            raise HarvibError(f"{path}: holds {kind} {names}; name one")
        name = names[0]
    arrays, attrs = store.read_run(kind, name)
    return name, arrays, attrs
