"""What a script run by YADE with -x sees of IPython: whether it was imported before the script, and
what `import IPython` gives it then. Writes JSON to argv[1]."""
import json
import sys

before = sorted(name for name in sys.modules if name == "IPython" or name.startswith("IPython."))
import IPython  # noqa: E402
from IPython.terminal.embed import InteractiveShellEmbed  # noqa: E402

with open(sys.argv[1], "w") as f:
    json.dump({"before": before, "file": IPython.__file__, "version": IPython.__version__,
               "shell": f"{InteractiveShellEmbed.__module__}.{InteractiveShellEmbed.__qualname__}",
               "yade_sees": int(yade.runtime.ipython_version)}, f)  # noqa: F821 (YADE's namespace)
