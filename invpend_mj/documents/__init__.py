"""The three documents, one package each: what the document says (its parameters, printed values and
design specifications, and the bundled models that reproduce it): data only. The claims ``invpend reproduce``
checks against each (scenarios, verdicts, figures) live beside reproduce: ``invpend_mj.app.reproduce.docNNN``.

* ``doc000``: Lazar & Pastor, the aircraft with a thrust-vectored nozzle as an inverted pendulum.
* ``doc001``: Hamidi-Hashemi (1973), the cart-pendulum with theta, theta_dot and x_dot feedback.
* ``doc002``: Katupitiya, the cart-pendulum by root locus and pole placement.
"""

from __future__ import annotations

from types import ModuleType

from invpend_mj.documents import doc000, doc001, doc002
from invpend_mj.params import PlantParams

DOCUMENTS: dict[str, ModuleType] = {"000": doc000, "001": doc001, "002": doc002}
"""Document number -> its package."""

MODELS: dict[str, str] = {**doc002.MODELS, **doc001.MODELS, **doc000.MODELS}
"""Every bundled model -> its one-line description."""

DESIGNED_ON: dict[str, str] = {doc000.FREE_MODEL: doc000.MODEL}
"""Free airframes whose law is designed on a pendulum model (doc 000's airframe flies its pendulum's design); a file
is matched to one by its compiled model, whether named or given by its path (``invpend_mj.design.laws.flown_as``)."""

PLANTS: dict[str, PlantParams] = {doc.MODEL: doc.PARAMS for doc in DOCUMENTS.values()}
"""Bundled model -> the parameters of the document whose analytic model it is."""


def plant_of(model: str) -> PlantParams | None:
    """Return the analytic parameters a model's law is designed on (None for a user's model)."""
    return PLANTS.get(DESIGNED_ON.get(model, model))
