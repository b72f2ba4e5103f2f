"""ezdxf, imported so that no ``ezdxf.ini`` in the working directory steers it.

ezdxf reads its configuration when first imported, from the user's
``~/.config/ezdxf/ezdxf.ini``, then from ``./ezdxf.ini`` in whatever folder
the script runs in, then from ``$EZDXF_CONFIG_FILE``.  A file lying in the
working directory must not change what the library reads (a malformed one
made clean files fail; a UTF-16 one made ezdxf call ``exit(1)``), so the first
import happens with an empty temporary folder as the working directory, and
the folder is restored at once.  The user's own and the environment's
configuration still apply.  When ezdxf was imported before (by the caller),
it is used as it is.

ezdxf logs what its recovering loader repairs (``recovered invalid integer
value ...``); with no logging configured, Python's last-resort handler would
print that to stderr beside the one error line the command gives.  The
``ezdxf`` logger gets a :class:`logging.NullHandler`, as a library's logger
should: a script that configures logging still sees the messages.
"""

from __future__ import annotations

import logging
import os
import sys
import tempfile
import threading
from typing import Any

from geoml_math._lazy import require

__all__ = ["ezdxf_module"]

_LOCK = threading.Lock()

logging.getLogger("ezdxf").addHandler(logging.NullHandler())


def ezdxf_module() -> Any:
    """The ezdxf package, first imported away from the working directory.

    Returns
    -------
    module
    """
    module = sys.modules.get("ezdxf")
    if module is not None:
        return module
    with _LOCK:
        module = sys.modules.get("ezdxf")
        if module is not None:
            return module
        try:
            here = os.getcwd()
        except OSError:  # the working directory is gone: nothing to read there
            return require("ezdxf", "reading and writing DXF")
        with tempfile.TemporaryDirectory(prefix="geoml-math-ezdxf-") as empty:
            os.chdir(empty)
            try:
                return require("ezdxf", "reading and writing DXF")
            finally:
                os.chdir(here)
