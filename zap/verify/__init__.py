"""Layer 5: the geometric digital twin ``G_contact``.

``Verifier(assembly).check(part, placed) -> Verdict`` decides whether a part can
be inserted into the parts already placed, by a translation or a screw motion,
without cutting into them; ``Verifier.save()`` writes its blocking relation to the
disk cache once per run. Modules: ``verdict`` (Reason, Verdict), ``motions``,
``candidates`` (which motions to try), ``parts`` (sampled geometry, contacts),
``relation`` (blocking bitmasks and their cache), ``verifier`` (the facade);
see ``docs/verifier.md`` for the exact semantics.
"""

from zap.verify.config import VerifierConfig
from zap.verify.motions import Motion
from zap.verify.verdict import Reason, Screw, Verdict, minimal_hitting_set
from zap.verify.verifier import Verifier

__all__ = ["Motion", "Reason", "Screw", "Verdict", "Verifier", "VerifierConfig", "minimal_hitting_set"]
