"""DVC stage `text_encoder`: every entity/relation name -> data/embeddings/semantic/vectors.safetensors,
plus the token dictionary data/embeddings/semantic/dictionary.json."""

from pipeline.encoders.flows import text_encoder_flow
from pipeline.encoders.store import save_vectors
from pipeline.io import atomic_directory, atomic_write_json
from pipeline.orchestration import run_stage
from pipeline.params import load_params


def main() -> None:
    params = load_params()
    p, paths = params.text_encoder, params.paths
    result = text_encoder_flow(paths.graph_dirs, p, params.seed, ".cache/text_encoder")
    with atomic_directory(paths.semantic) as tmp:
        result.dictionary.save(tmp / "dictionary.json")
        save_vectors(tmp / "vectors.safetensors", result.dictionary.names, result.vectors,
                     model=p.model_path, pooling=p.pooling, fingerprint=result.model_fingerprint)
    atomic_write_json(paths.text_encoder_report, {
        "names": len(result.dictionary.names),
        "dim": int(result.vectors.shape[1]),
        "encoded_now": result.encoded,
        "seconds": round(result.seconds, 2),
    })


if __name__ == "__main__":
    run_stage(main)
