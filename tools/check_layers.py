#!/usr/bin/env python3
"""Checks that the code keeps its layers (docs/architecture.md): a file in src/LAYER or
include/spamguv/LAYER includes spamguv headers only from its own layer and the layers below it.

    check_layers.py [ROOT]

Prints each include that reaches up a layer (or names a header outside the layers) and exits
non-zero if there is one.
"""
import pathlib
import re
import sys

# Bottom to top; a layer may use every layer before it in this list.
LAYERS = ["core", "particles", "geometry", "operators", "physics", "solvers", "timestepping",
          "io", "studies", "app"]
INCLUDE = re.compile(r'^\s*#\s*include\s+"spamguv/([^"]+)"', re.M)


def layer_of(path, root):
    parts = path.relative_to(root).parts
    top = parts[2] if parts[0] == "include" else parts[1]
    return top if top in LAYERS and len(parts) > (3 if parts[0] == "include" else 2) else None


def main():
    root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".").resolve()
    files = sorted(list((root / "src").rglob("*.cpp")) + list((root / "include/spamguv").rglob("*.hpp")))
    bad = []
    for f in files:
        own = layer_of(f, root)
        if own is None:
            bad.append(f"{f.relative_to(root)}: not inside a layer folder ({', '.join(LAYERS)})")
            continue
        for inc in INCLUDE.findall(f.read_text()):
            target = inc.split("/")[0]
            if target not in LAYERS or "/" not in inc:
                bad.append(f"{f.relative_to(root)}: includes spamguv/{inc}, which is in no layer")
            elif LAYERS.index(target) > LAYERS.index(own):
                bad.append(f"{f.relative_to(root)} ({own}) includes spamguv/{inc} ({target}, a layer above)")
    for line in bad:
        print(line)
    if bad:
        return 1
    print(f"PASS: {len(files)} files, every spamguv include from its own layer or one below "
          f"({' < '.join(LAYERS)})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
