"""Write to OUT the names among NAME... that the built YADE does not have, and construct the others.
usage: bin/yade -n -x classes.py OUT NAME..."""
import sys

from yade import wrapper

out, names = sys.argv[1], sys.argv[2:]
missing = [n for n in names if not hasattr(wrapper, n)]
for n in names:
    if n not in missing:
        getattr(wrapper, n)()  # a class that loads but cannot be made fails here
with open(out, "w") as f:
    f.write(" ".join(missing))
