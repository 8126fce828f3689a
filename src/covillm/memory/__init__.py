"""A memory of components: geometric signatures of parts the operator has named, and suggestions.

:mod:`.signature` measures a detection's top face (area, dimensions, height above its support,
circularity, aspect ratio, Hu moments, radial spread, metres per pixel); :mod:`.match` scores a
signature against the remembered names (pixel-scaled, learned spread, χ² acceptance, open set);
:mod:`.store` keeps named signatures in SQLite beside the runs index and suggests names with a
confidence; :mod:`.confirm` turns the operator's "yes" / "as
suggested" into naming words the planner already understands. Nothing is classified from memory
without the operator's confirmation unless ``planner.trust_memory`` is set.
"""

from covillm.memory.confirm import confirmation_messages, is_confirmation
from covillm.memory.errors import ComponentMemoryError
from covillm.memory.signature import Signature, signature, signatures
from covillm.memory.store import MEMORY_NAME, ComponentMemory

__all__ = [
    "MEMORY_NAME",
    "ComponentMemory",
    "ComponentMemoryError",
    "Signature",
    "confirmation_messages",
    "is_confirmation",
    "signature",
    "signatures",
]
