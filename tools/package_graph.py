"""Print the import graph between ecuboost's top-level packages and modules as a Mermaid diagram.

Run: ``python tools/package_graph.py`` (needs grimp, installed with the test extras). The graph is
drawn from the code's import statements; docs/architecture.md embeds its output and a test checks
that the two agree.
"""

import sys

import grimp

ROOT = "ecuboost"
LEAVES = ("errors", "tomlfile", "jsonfile", "atomicfile", "budget")
"""Leaf modules every layer may use (exceptions, TOML files, JSON writing, atomic output files, run budgets), left out of the drawing."""


def top_level(module):
    """The top-level package or module of ``module`` below ecuboost (e.g. 'ecuboost.hil.bench' -> 'hil')."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else parts[0]


def package_edges():
    """Sorted (importer, imported) pairs of top-level ecuboost parts that import each other."""
    graph = grimp.build_graph(ROOT, cache_dir=None)
    edges = set()
    for module in graph.modules:
        for imported in graph.find_modules_directly_imported_by(module):
            a, b = top_level(module), top_level(imported)
            if a != b and ROOT not in (a, b) and b not in LEAVES:
                edges.add((a, b))
    return sorted(edges)


def mermaid(edges):
    """The Mermaid flowchart text (top to bottom) of ``edges``."""
    lines = ["flowchart TD"]
    lines += [f"    {a} --> {b}" for a, b in edges]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.stdout.write(mermaid(package_edges()))
