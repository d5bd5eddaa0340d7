"""Old import location of the configuration helpers, kept for :mod:`.scenarios` only.

Everything lives in :mod:`ftfc_gym._config`; import it from there.
"""

from ftfc_gym._config import choice, from_typed_dict
from ftfc_gym._config import strict_from_dict as from_dict

__all__ = ["choice", "from_dict", "from_typed_dict"]
