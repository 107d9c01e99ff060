"""DVC stage `split`: data/graphs/ -> data/subgraphs/, data/random_graphs/, data/splits.json."""

from pipeline.graphs.flows import split_flow
from pipeline.graphs.random_graphs import novel_share
from pipeline.graphs.store import write_graphs
from pipeline.io import atomic_write_json
from pipeline.orchestration import run_stage
from pipeline.params import load_params


def main() -> None:
    params = load_params()
    p, paths = params.split, params.paths
    result = split_flow(paths.graphs, p.test_products, p.subgraphs, p.min_steps, p.max_steps,
                        p.random_graphs_per_level, p.random_min_steps, p.random_max_steps, params.seed)
    random_all = [g for graphs in result.random.values() for g in graphs]
    splits = {
        "train": [g.graph_id for g in result.train],
        "train_subgraphs": [g.graph_id for g in result.subgraphs],
        "test": [g.graph_id for g in result.test],
        **{f"random_{level}": [g.graph_id for g in graphs] for level, graphs in result.random.items()},
    }
    write_graphs(result.subgraphs, paths.subgraphs)
    write_graphs(random_all, paths.random_graphs)
    atomic_write_json(paths.splits, splits)
    atomic_write_json(paths.split_report, {
        "train_graphs": len(result.train),
        "train_subgraphs": len(result.subgraphs),
        "test_graphs": len(result.test),
        **{f"random_{level}_graphs": len(graphs) for level, graphs in result.random.items()},
        # share of a level's operations whose (action, objects, destinations, tools) no training operation has
        **{f"random_{level}_novel_operations": round(novel_share(graphs, result.train), 3)
           for level, graphs in result.random.items()},
        "subgraph_steps_mean": round(sum(len(g.steps()) for g in result.subgraphs) / max(1, len(result.subgraphs)), 3),
    })


if __name__ == "__main__":
    run_stage(main)
