"""Start YADE's main script (argv[1]) as __main__, as bin/yade does, without the two servers YADE
opens on every network address at start: the TCP Python prompt (port 9000 up, a shell into the
user's account behind a six-letter cookie) and the XML-RPC info provider (port 21000 up). Campaign,
benchmark and test runs need neither. YADE_SERVERS=1 keeps them (interactive use). YADE's sources
stay as Debian ships them: the servers are skipped by replacing yade.remote.runServers at import.
"""

import importlib.abc
import importlib.util
import os
import sys


class _NoServers(importlib.abc.MetaPathFinder):
    """Imports yade.remote as usual, then makes its runServers a no-op."""

    def find_spec(self, name, path, target=None):
        if name != "yade.remote":
            return None
        sys.meta_path.remove(self)  # the real finder for the real module
        spec = importlib.util.find_spec(name)
        exec_module = spec.loader.exec_module

        def exec_without_servers(module):
            exec_module(module)
            module.runServers = lambda: None

        spec.loader.exec_module = exec_without_servers
        return spec


def _start(program: str):
    """Run YADE's main script in this process's own __main__ namespace: YADE's modules look up
    __main__.__builtins__ as a module, which runpy's temporary __main__ would give as a dict."""
    if os.environ.get("YADE_SERVERS") != "1":
        sys.meta_path.insert(0, _NoServers())
    sys.argv[0] = program
    namespace = sys.modules["__main__"].__dict__  # this file's globals: YADE's script defines its own
    namespace["__file__"] = program
    with open(program) as f:
        code = compile(f.read(), program, "exec")
    exec(code, namespace)


if __name__ == "__main__":
    _start(sys.argv.pop(1))
