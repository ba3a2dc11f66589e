"""Train a behaviour-cloning policy with robomimic on demonstrations cip_bt recorded.

Teach a task (``cip-bt teach``, which saves its graph), export its demonstrations, and
train robomimic's BC on them, offline on the CPU:

    .venv/bin/cip-bt dataset export box-sorting out/box.hdf5
    PYTHONPATH=. .venv/bin/python examples/robomimic_bc.py out/box.hdf5 --out out/bc

The policy maps the six low-dimensional observations cip_bt writes to the action of
each step, the 15-D setpoint the tracker commands (the next sample). There are no
rollouts: robomimic cannot create cip_bt's PyBullet scene. The script prints the loss
of each epoch, saves the policy as a robomimic checkpoint, loads it back as robomimic's
``RolloutPolicy`` and prints its action for the first recorded observation next to the
recorded action. Needs robomimic with a CPU torch (``docs/datasets.md``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from cip_bt.atomic import atomic_path
from cip_bt.dataset.layout import OBS_KEYS

POLICY_OBS = list(OBS_KEYS)
"""The observations the policy sees: cip_bt's six (robomimic's default list names an
``object`` key, which cip_bt's files do not have)."""

_LIBRARIES: list = []  # a torch Library unregisters its definitions when it is collected


def import_torchvision_on_cpu() -> None:
    """Import torchvision where its compiled operators cannot load.

    PyPI's torchvision is built against CUDA; beside a CPU-only torch its extension
    does not load, and importing it fails on ``torchvision::nms``, an operator whose
    schema it expects the extension to have declared. robomimic imports torchvision
    only for image models; declaring the two operators it needs lets the rest import.
    Does nothing where torchvision imports by itself.
    """
    import torch

    try:
        import torchvision  # noqa: F401
        return
    except RuntimeError as exc:
        if "torchvision::nms" not in str(exc):
            raise
    for name in [m for m in sys.modules if m == "torchvision" or m.startswith("torchvision.")]:
        del sys.modules[name]
    library = torch.library.Library("torchvision", "DEF")
    library.define("nms(Tensor dets, Tensor scores, float iou_threshold) -> Tensor")
    library.define("qnms(Tensor dets, Tensor scores, float iou_threshold) -> Tensor")
    _LIBRARIES.append(library)
    import torchvision  # noqa: F401, F811


def bc_config(dataset: Path, out: Path, *, batch_size: int, seed: int):
    """robomimic's BC configuration, for cip_bt's observations, offline, on the CPU."""
    from robomimic.config import config_factory

    config = config_factory("bc")
    with config.values_unlocked():
        config.train.data = str(dataset)
        config.train.output_dir = str(out)
        config.train.cuda = False
        config.train.seed = seed
        config.train.batch_size = batch_size
        config.train.num_data_workers = 0
        config.experiment.name = "cip_bt_bc"
        config.experiment.validate = False
        config.experiment.rollout.enabled = False  # no robomimic environment for the scene
        config.experiment.logging.log_tb = False
        config.observation.modalities.obs.low_dim = list(POLICY_OBS)
        config.algo.actor_layer_dims = (256, 256)
    return config


def train(dataset: Path, out: Path, *, epochs: int, steps: int, batch_size: int, seed: int):
    """Train BC; return the checkpoint's path and the loss of each epoch."""
    import_torchvision_on_cpu()
    import robomimic.utils.file_utils as file_utils
    import robomimic.utils.obs_utils as obs_utils
    import robomimic.utils.torch_utils as torch_utils
    import robomimic.utils.train_utils as train_utils
    import torch
    from robomimic.algo import algo_factory

    config = bc_config(dataset, out, batch_size=batch_size, seed=seed)
    np.random.seed(seed)
    torch.manual_seed(seed)
    obs_utils.initialize_obs_utils_with_config(config)
    device = torch_utils.get_torch_device(try_to_use_cuda=False)
    shape_meta = file_utils.get_shape_metadata_from_dataset(str(dataset), all_obs_keys=POLICY_OBS)
    env_meta = file_utils.get_env_metadata_from_dataset(str(dataset))
    model = algo_factory(
        config.algo_name,
        config,
        obs_key_shapes=shape_meta["all_shapes"],
        ac_dim=shape_meta["ac_dim"],
        device=device,
    )
    trainset, _ = train_utils.load_data_for_training(config, obs_keys=shape_meta["all_obs_keys"])
    loader = torch.utils.data.DataLoader(
        trainset,
        batch_size=batch_size,
        shuffle=True,
        num_workers=0,
        drop_last=True,
        generator=torch.Generator().manual_seed(seed),
    )
    losses = []
    for epoch in range(1, epochs + 1):
        log = train_utils.run_epoch(model=model, data_loader=loader, epoch=epoch, num_steps=steps)
        model.on_epoch_end(epoch)
        losses.append(float(log["Loss"]))
    checkpoint = out / "model.pth"
    out.mkdir(parents=True, exist_ok=True)
    with atomic_path(checkpoint) as tmp:
        train_utils.save_model(model, config, env_meta, shape_meta, str(tmp))
    return checkpoint, losses


def first_step(dataset: Path) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """The first observation of ``demo_0`` and the action recorded for it."""
    import h5py

    with h5py.File(dataset, "r") as f:
        demo = f["data/demo_0"]
        return {k: demo["obs"][k][0] for k in POLICY_OBS}, demo["actions"][0]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("dataset", type=Path, help="an HDF5 file of cip-bt dataset export")
    parser.add_argument("--out", type=Path, default=Path("out/bc"), help="checkpoint folder")
    parser.add_argument("--epochs", type=int, default=10)
    parser.add_argument("--steps", type=int, default=50, help="gradient steps per epoch")
    parser.add_argument("--batch-size", type=int, default=64)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    checkpoint, losses = train(
        args.dataset,
        args.out,
        epochs=args.epochs,
        steps=args.steps,
        batch_size=args.batch_size,
        seed=args.seed,
    )
    for epoch, loss in enumerate(losses, start=1):
        print(f"epoch {epoch:3d}: loss {loss:.5f}")
    import robomimic.utils.file_utils as file_utils

    policy, _ = file_utils.policy_from_checkpoint(ckpt_path=str(checkpoint), device="cpu")
    policy.start_episode()
    obs, recorded = first_step(args.dataset)
    action = policy(obs)
    print(f"saved {checkpoint}; policy action for demo_0's first step:")
    print(f"  position {np.round(action[:3], 4)} m, recorded {np.round(recorded[:3], 4)} m")
    print(f"  g {action[13]:.4f} m, recorded {recorded[13]:.4f} m")
    return 0


if __name__ == "__main__":
    sys.exit(main())
