"""Start YADE's main script (argv[1]) as __main__, as bin/yade does, with two changes made at import
(YADE's sources stay as Debian ships them):
- No servers. At start YADE opens a TCP Python prompt (port 9000 up, a shell into the user's
  account behind a six-letter cookie) and an XML-RPC info provider (port 21000 up), on every
  network address. Campaign, benchmark and test runs need neither: yade.remote.runServers is made a
  no-op. YADE_SERVERS=1 keeps them (interactive use).
- IPython only when the prompt is wanted. YADE imports IPython at start (yade.runtime, for its
  version) and builds its shell before running a script, even with -x, which exits after the
  script: about half a second per YADE process, of which the paper grid starts 70. While
  yade.runtime loads, stand-ins take IPython's place: its version (read from its release module,
  which imports nothing) and a shell class. Built, that class takes the stand-ins away and gives the real shell, unless the
  script was started with -x, so the prompt, or a script, always gets the real IPython.
"""

import importlib.abc
import importlib.util
import os
import sys
import types
from pathlib import Path

_STAND_INS = ("IPython", "IPython.terminal", "IPython.terminal.embed")


class _AtImport(importlib.abc.MetaPathFinder):
    """Imports one module as usual, with `before` called ahead of its code and `after` on it."""

    def __init__(self, name, before=lambda: None, after=lambda module: None):
        self.name, self.before, self.after = name, before, after

    def find_spec(self, name, path, target=None):
        if name != self.name:
            return None
        sys.meta_path.remove(self)  # the real finder for the real module
        spec = importlib.util.find_spec(name)
        exec_module = spec.loader.exec_module

        def exec_changed(module):
            self.before()
            exec_module(module)
            self.after(module)

        spec.loader.exec_module = exec_changed
        return spec


def _without_servers(module):
    module.runServers = lambda: None


class _ShellWhenWanted:
    """What YADE's main script takes for IPython's InteractiveShellEmbed (it sets config and banner1
    on the class, builds one shell, calls it unless -x was given)."""

    def __new__(cls, *args, **kwargs):
        for name in _STAND_INS:
            sys.modules.pop(name, None)
        if sys.modules["yade.runtime"].opts.exitAfter:
            return object.__new__(cls)  # YADE exits after the script: never called
        from IPython.terminal.embed import InteractiveShellEmbed
        for key in ("config", "banner1"):
            if key in cls.__dict__:
                setattr(InteractiveShellEmbed, key, cls.__dict__[key])
        return InteractiveShellEmbed(*args, **kwargs)

    def enable_gui(self, gui):
        pass


def _ipython_version() -> str:
    """IPython's version, from IPython/core/release.py run alone: the package is not imported."""
    package = Path(importlib.util.find_spec("IPython").submodule_search_locations[0])
    release: dict = {}
    exec(compile((package / "core" / "release.py").read_text(), "IPython/core/release.py", "exec"), release)
    return release["__version__"]


def _stand_in_ipython():
    if "IPython" in sys.modules:  # imported before YADE (yade -L): the real one stays
        return
    modules = {name: types.ModuleType(name, "a stand-in while YADE starts") for name in _STAND_INS}
    modules["IPython"].__path__ = []
    modules["IPython"].__version__ = _ipython_version()
    modules["IPython.terminal.embed"].InteractiveShellEmbed = _ShellWhenWanted
    sys.modules.update(modules)


def _start(program: str):
    """Run YADE's main script in this process's own __main__ namespace: YADE's modules look up
    __main__.__builtins__ as a module, which runpy's temporary __main__ would give as a dict."""
    if os.environ.get("YADE_SERVERS") != "1":
        sys.meta_path.insert(0, _AtImport("yade.remote", after=_without_servers))
    sys.meta_path.insert(0, _AtImport("yade.runtime", before=_stand_in_ipython))
    sys.argv[0] = program
    namespace = sys.modules["__main__"].__dict__  # this file's globals: YADE's script defines its own
    namespace["__file__"] = program
    with open(program) as f:
        code = compile(f.read(), program, "exec")
    exec(code, namespace)


if __name__ == "__main__":
    _start(sys.argv.pop(1))
