"""Write a published MIP-MCPP instance's mega-cell graph and roots as the pickle the scripts here read.

    python dump_instance.py ../../../../shared/benchmarks/mcpp/mip-mcpp/instances/maze_large-30x30-k8.istc.json 8 ml.pkl
"""
import pickle
import sys

import sweepopt
from sweepopt.coverage.tree_plans import tree_setup

if __name__ == "__main__":
    path, k, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    inst = sweepopt.load_instance(path, robots=k)
    decomp, roots, _ = tree_setup(inst, None)
    with open(out, "wb") as fh:
        pickle.dump((decomp.graph, roots), fh)
    print(f"{out}: {decomp.graph.number_of_nodes()} vertices, {decomp.graph.number_of_edges()} edges, roots {roots}")
