"""DVC stage `ingest`: data/documents/*.md -> data/graphs/, data/triples.parquet, data/products.json.

Fails with every document error (file:line: what) and writes nothing if any document is bad.
"""

from pipeline.graphs.flows import document_paths, ingest_flow, raise_for_errors
from pipeline.graphs.store import write_graphs
from pipeline.graphs.tables import corpus_summary, product_summary, write_triples_parquet
from pipeline.io import atomic_write_json
from pipeline.orchestration import run_stage
from pipeline.params import load_params


def main() -> None:
    params = load_params()
    paths = params.paths
    outcomes = ingest_flow(document_paths([params.ingest.documents_dir]))
    raise_for_errors(outcomes)
    graphs = [o.graph for o in outcomes]
    products = {o.document.product: {"title": o.document.title, "document": o.path,
                                     **product_summary(o.document, o.graph)}
                for o in outcomes}

    write_graphs(graphs, paths.graphs)
    write_triples_parquet(graphs, paths.triples)
    atomic_write_json(paths.products, products)
    atomic_write_json(paths.ingest_report, {
        **corpus_summary([o.document for o in outcomes], graphs),
        "per_product": {p: {k: v for k, v in s.items() if k in ("steps", "operations", "triples")}
                        for p, s in products.items()},
    })


if __name__ == "__main__":
    run_stage(main)
