"""The ``paths`` section of params.yaml: every file and directory a stage reads or writes.

It is the one source of the pipeline's data paths: dvc.yaml interpolates them
(``${paths.graphs}`` in a stage's cmd, deps, outs, metrics and plots), the stage scripts read
them from ``load_params().paths``. A path changed here changes the stage definitions DVC
sees, so no stage lists ``paths`` in its ``params:``. The documents a run starts from are
``ingest.documents_dir`` (a knob of the ingest stage). File names inside an output directory
(``test.json`` in ``qa``, ``yolo/`` in ``scenes``) belong to the stage that writes it.
"""

from __future__ import annotations

from pathlib import PurePosixPath
from typing import Annotated

from pydantic import model_validator

from pipeline.params.base import FieldError, Section, rule


def _relative(value: str) -> bool:
    path = PurePosixPath(value)
    return (value != "" and "\\" not in value and not path.is_absolute() and path.as_posix() == value
            and value != "." and ".." not in path.parts)


RepoPath = Annotated[str, rule(_relative, "a relative path inside the repository (a/b, no trailing /, no ..)")]


class PathsParams(Section):
    # ingest
    graphs: RepoPath                 # one <PRODUCT>.json knowledge graph a product
    triples: RepoPath                # every triple of every product, one row each (parquet)
    products: RepoPath               # each product's title, document and counts
    ingest_report: RepoPath
    # split
    subgraphs: RepoPath              # contiguous step runs cut from the training graphs
    random_graphs: RepoPath          # recombined steps / operations under new product ids
    splits: RepoPath                 # the graph ids of each split
    split_report: RepoPath
    # qa
    qa: RepoPath                     # {train,test,random}.json
    qa_report: RepoPath
    # text_encoder
    semantic: RepoPath               # dictionary.json and vectors.safetensors
    text_encoder_report: RepoPath
    # graph_encoder
    graph_encoder: RepoPath          # the CompGCN checkpoint
    structural: RepoPath             # <graph_id>.safetensors
    graph_encoder_report: RepoPath
    graph_encoder_loss: RepoPath     # plot
    # align
    qa_model: RepoPath               # the trained QA model
    align_report: RepoPath
    align_curve: RepoPath            # plot
    # evaluate
    handwritten: RepoPath            # the hand-written test set (git-tracked input, never trained on)
    predictions: RepoPath            # {test,random,handwritten}.json
    qa_metrics: RepoPath
    # the comparison
    comparison_train: RepoPath       # the comparison's training pairs
    baselines: RepoPath              # METHOD.json and METHOD/ (predictions) a baseline
    ablations: RepoPath              # NAME.json and NAME/ (predictions) an ablation
    efficiency: RepoPath             # NAME.json a sample-efficiency point (ours and the baseline)
    zero_shot: RepoPath              # the zero-shot row's predictions ({test,random}.json)
    zero_shot_report: RepoPath       # its metrics
    comparison_markdown: RepoPath
    comparison_report: RepoPath
    comparison_plots: RepoPath       # scores.png, latency.png, efficiency.png
    # vision
    objects: RepoPath                # meshes and catalogue.json
    objects_report: RepoPath
    scenes: RepoPath                 # rendered scenes, annotations, yolo/ (the YOLO dataset)
    scene_examples: RepoPath         # example images
    scenes_report: RepoPath
    detector: RepoPath               # the YOLO11-seg model
    detector_examples: RepoPath      # detection examples
    detector_report: RepoPath
    detector_curve: RepoPath         # plot
    # grasp
    grasp_episodes: RepoPath         # episodes.json and frame strips
    grasp_metrics: RepoPath
    # report
    report_markdown: RepoPath
    report_html: RepoPath
    report_plots: RepoPath           # `dvc plots` as PNG

    @model_validator(mode="after")
    def _distinct(self) -> PathsParams:
        seen: dict[str, str] = {}
        for key, value in self.model_dump().items():
            if value in seen:
                raise FieldError(key, f"must differ from paths.{seen[value]}, got {value!r} for both")
            seen[value] = key
        return self

    # ------------------------------------------------------------------ derived paths

    @property
    def graph_dirs(self) -> list[str]:
        """Every graph directory: products, subgraphs, random graphs."""
        return [self.graphs, self.subgraphs, self.random_graphs]

    def qa_file(self, name: str) -> str:
        """``qa``'s file of one QA set (train, test, random)."""
        return f"{self.qa}/{name}.json"

    def qa_files(self, *names: str) -> dict[str, str]:
        """``{name: qa_file(name)}``, by default of the synthesized scored sets (test, random)."""
        return {name: self.qa_file(name) for name in (names or ("test", "random"))}

    def prediction_file(self, name: str) -> str:
        """evaluate's predictions of one QA set."""
        return f"{self.predictions}/{name}.json"
