"""ultralytics without network access: call :func:`offline_ultralytics` before importing it.

Every place ultralytics 8.4 would reach the network, and what turns it off:

- online check at import (``utils.is_online``): ``YOLO_OFFLINE=1``;
- settings sync, anonymous events and crash reports: settings ``sync: false``;
- logger integrations (clearml, comet, dvc, mlflow, raytune, tensorboard, wandb) and
  the editor/exporter hints: settings ``false`` each; this project writes its own curves;
- the Arial.ttf download for plots (``checks.check_font``): a local font (matplotlib's
  DejaVuSans) placed where ultralytics looks first, ``<config dir>/Ultralytics/Arial.ttf``;
- pip auto-install of missing requirements: ``YOLO_AUTOINSTALL=false``;
- the AMP self-check on CUDA, which downloads yolo26n.pt as a reference
  (``checks.check_amp``): replaced by its outcome without the comparison, AMP on CUDA;
- weights: only a local file is ever loaded (``load_weights``); a bare name such as
  ``yolo11n-seg.pt`` would be a download and is refused.

It also imports torch before ultralytics, whose ``OMP_NUM_THREADS=1`` default would
otherwise leave this process's torch with one thread; and every ``train``, ``val`` and
``predict`` call (its ``select_device``) sets torch to ``cpu_count - 1`` threads, 1 on
2 cores, for the rest of the process: :func:`torch_threads_kept` undoes that.

Settings, fonts, weights and runs all live under the project's ``.cache/ultralytics``.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from pipeline.errors import ConfigError

CONFIG_DIR = Path(".cache/ultralytics")
INTEGRATIONS = ("clearml", "comet", "dvc", "mlflow", "raytune", "tensorboard", "wandb", "vscode_msg", "openvino_msg")


def offline_ultralytics(config_dir: Path = CONFIG_DIR) -> None:
    """Set up ultralytics to run with no network access (idempotent)."""
    config_dir = config_dir.resolve()
    os.environ["YOLO_OFFLINE"] = "1"
    os.environ["YOLO_AUTOINSTALL"] = "false"
    os.environ["YOLO_CONFIG_DIR"] = str(config_dir)
    os.environ.setdefault("YOLO_VERBOSE", "false")
    user_dir = config_dir / "Ultralytics"
    user_dir.mkdir(parents=True, exist_ok=True)
    font = user_dir / "Arial.ttf"
    if not font.exists():
        import matplotlib

        shutil.copyfile(Path(matplotlib.get_data_path()) / "fonts" / "ttf" / "DejaVuSans.ttf", font)

    # ultralytics sets OMP_NUM_THREADS=1 on import when it is unset, and a torch first imported
    # after that sizes its thread pool to one thread (measured: the detector stage trained at
    # 0.27 batches/s instead of 0.45 on 2 cores); imported first, torch keeps the machine's
    import torch  # noqa: F401
    from ultralytics import settings
    from ultralytics.engine import trainer
    from ultralytics.utils import checks

    settings.update({"sync": False, **{name: False for name in INTEGRATIONS},
                     "datasets_dir": str(config_dir / "datasets"), "weights_dir": str(config_dir / "weights"),
                     "runs_dir": str(config_dir / "runs")})
    if getattr(trainer.check_amp, "__name__", "") != "_amp_without_download":
        def _amp_without_download(model, *args, **kwargs) -> bool:
            # ultralytics' answer without its reference-model comparison: AMP on CUDA only
            return next(model.parameters()).device.type == "cuda"

        trainer.check_amp = _amp_without_download
        checks.check_amp = _amp_without_download


def load_weights(path: str | Path) -> Path:
    """A local weights file, checked; never a name ultralytics would download."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"detector.weights: {path} is not a local file (weights are never downloaded)")
    return path


@contextmanager
def torch_threads_kept() -> Iterator[None]:
    """Restore this process's torch thread count after an ultralytics call (its
    ``select_device`` leaves 1 thread on 2 cores: after one ``predict`` the detector
    stage's part classifier trained an epoch in 18 s instead of 11)."""
    import torch

    threads = torch.get_num_threads()
    try:
        yield
    finally:
        torch.set_num_threads(threads)
