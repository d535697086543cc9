"""The §7 taxonomy as a report (``graspkit taxonomy [CONFIG]``): the generic sieve of a model and the
census of one grasp, as a dictionary (JSON) or text.
"""

from __future__ import annotations

from ..analysis.taxonomy import Sieve, census, sieve
from ..core.fgm import BlockSystem
from ..core.rank import DEFAULT_RTOL


def _sieve_of(system: BlockSystem | None, model: str) -> Sieve:
    """The sieve of ``system``'s model (of its own structure for a custom system), else of ``model``."""
    if system is None:
        return sieve(model)
    return sieve(system if system.model == "custom" else system.model)


def taxonomy_report(system: BlockSystem | None = None, model: str = "soft_synergy",
                    rtol: float = DEFAULT_RTOL) -> dict:
    """For ``graspkit taxonomy [CONFIG] --format json``: the generic sieve of the model, and the
    census of the grasp when one is given (``{"sieve": ..., "census": ...}``)."""
    sv = _sieve_of(system, model)
    out = {"sieve": sv.to_dict()}
    if system is not None:
        out["census"] = census(system, rtol).to_dict()
    return out


def taxonomy_text(system: BlockSystem | None = None, model: str = "soft_synergy", rtol: float = DEFAULT_RTOL) -> str:
    """Text version of :func:`taxonomy_report`."""
    sv = _sieve_of(system, model)
    parts = [sv.text()]
    if system is not None:
        parts.append(census(system, rtol).text())
    return "\n\n".join(parts)
