"""Dataset specs: what to generate, parsed and validated into a typed :class:`DatasetSpec`.

The minimal form (docs/dataset-spec.md describes every key)::

    name: my-set
    sequences:
      - {scene: tunnel, frames: 200, seed: 1}             # a family name, with its randomized parameters
      - {scene: scenes/my-corridor.yaml, frames: 50}      # a scene file, relative to this spec file
      - {scene: roadside, frames: 100, params: {boulder: true}}
    label_rule: {match_translation: 0.15, match_rotation_deg: 1.0}

Extensions: a top-level ``seed`` (the dataset seed, overridden by ``--seed``; default 0), ``noise_seed``
(the noise draw over the same worlds, overridden by ``--noise-seed``; default none: see
:class:`DatasetSpec`) and ``description``; per sequence ``split`` (``train``, ``test`` or empty),
``name``, ``sensor`` (a sensor profile name, ``{profile: NAME, ...overrides}`` or sensor settings)
and ``platform`` (a motion prior), see :mod:`scenes.profiles`. A sequence without a ``seed`` gets one
derived from the dataset seed and its position (``SeedSequence(seed).spawn``).

The presets ``fd``, ``plaisir``, ``amsterdam`` and ``kitti01`` are spec files in ``simulator/presets``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from pathlib import Path

import numpy as np
import yaml

from slamfd.core import yamlload
from slamfd.core.cliargs import seed_problem
from slamfd.core.errors import SlamfdError, SpecError, did_you_mean, short_repr

PRESET_DIR = Path(__file__).resolve().parent / "presets"
SPLITS = ("train", "test", "")
_TOP_KEYS = ("name", "description", "seed", "noise_seed", "sequences", "label_rule")
_SEQ_KEYS = ("scene", "frames", "seed", "params", "split", "name", "sensor", "platform")


def presets() -> tuple[str, ...]:
    """Names of the built-in presets."""
    return tuple(sorted(p.stem for p in PRESET_DIR.glob("*.yaml")))


def valid_families() -> tuple[str, ...]:
    """Scene family and circuit names that a spec may use (from :mod:`scenes.registry`)."""
    from scenes.registry import FAMILIES

    return tuple(FAMILIES)


def circuit_names() -> tuple[str, ...]:
    """The circuit names (scenes that chain family sections), from :mod:`scenes.registry`."""
    from scenes.registry import FAMILIES

    return tuple(name for name, family in FAMILIES.items() if family.circuit)


def _err(source: str, path: str, value, problem: str) -> SpecError:
    return SpecError(f"{source}: {path}: {problem}, but was {short_repr(value)}")


@dataclass(frozen=True)
class SequenceSpec:
    """One sequence to generate.

    Attributes
    ----------
    scene : a family name, or the absolute path of a scene YAML file.
    frames : number of frames, >= 1.
    seed : the sequence seed (scene randomization and simulation both derive from it).
    params : family parameters (keyword arguments of ``make_scene``).
    split : ``train``, ``test`` or empty.
    name : display name (default: the scene entry).
    sensor : the spec's ``sensor:`` value as written (a profile name or a mapping), or None.
    platform : the spec's ``platform:`` value as written, or None.
    noise_seed : the dataset's noise draw (:attr:`DatasetSpec.noise_seed`), or None; the spec stores it
        once, at the top level, so :meth:`to_dict` leaves it out.
    """

    scene: str
    frames: int
    seed: int
    params: dict = field(default_factory=dict)
    split: str = ""
    name: str = ""
    sensor: str | dict | None = None
    platform: str | dict | None = None
    noise_seed: int | None = None

    @property
    def is_file(self) -> bool:
        """Whether the sequence's scene is a scene file rather than a family name."""
        return self.scene not in valid_families()

    def sensor_block(self, base: dict | None = None, source: str = "<spec>") -> dict:
        """The ``sensor:`` block to simulate this sequence with: its ``sensor`` and ``platform`` over the
        scene's own block ``base`` (see :func:`scenes.profiles.sequence_sensor`)."""
        from scenes.profiles import sequence_sensor

        return sequence_sensor(self.sensor, self.platform, base, source, "sequence")

    def to_dict(self) -> dict:
        """The sequence as a spec entry (a plain dict, defaults left out)."""
        d = {"scene": self.scene, "frames": self.frames, "seed": self.seed}
        if self.params:
            d["params"] = dict(self.params)
        if self.split:
            d["split"] = self.split
        if self.name:
            d["name"] = self.name
        if self.sensor is not None:
            d["sensor"] = self.sensor
        if self.platform is not None:
            d["platform"] = self.platform
        return d


@dataclass(frozen=True)
class DatasetSpec:
    """A validated dataset spec: named sequences, the dataset seed and the label rule.

    Attributes
    ----------
    name : the dataset name.
    seed : the dataset seed.
    sequences : tuple of :class:`SequenceSpec`, every seed resolved.
    label_rule : the label rule as a plain dict (validated by ``LabelRule.from_dict``).
    source : where it came from (a file path or ``preset:NAME``), for messages.
    noise_seed : None (the default): every sequence is simulated with the noise seed derived from its
        sequence seed alone, as always. An integer: the same worlds (scene, route, traffic: all from the
        sequence seeds) with an independent draw of the sensor, dropout and odometry noise, per sequence
        ``simulator.factory.sim_seed(seed, noise_seed)``.
    """

    name: str
    seed: int
    sequences: tuple[SequenceSpec, ...]
    label_rule: dict = field(default_factory=dict)
    source: str = "<spec>"
    description: str = ""
    noise_seed: int | None = None

    @property
    def total_frames(self) -> int:
        """Frames over every sequence."""
        return sum(s.frames for s in self.sequences)

    def to_dict(self) -> dict:
        """The spec as a plain dict, the form spec files hold."""
        d = {"name": self.name, "seed": self.seed}
        if self.noise_seed is not None:  # left out by default: a default spec's YAML (and bytes) as before
            d["noise_seed"] = self.noise_seed
        if self.description:
            d["description"] = self.description
        d["sequences"] = [s.to_dict() for s in self.sequences]
        d["label_rule"] = dict(self.label_rule)
        return d

    def to_yaml(self) -> str:
        """The canonical YAML of this spec (resolved seeds and paths): what a dataset stores as ``spec``."""
        return yaml.safe_dump(self.to_dict(), sort_keys=False, default_flow_style=None)

    def scaled(self, scale: float) -> DatasetSpec:
        """This spec with every sequence's frame count times ``scale`` (rounded, at least 1).

        A circuit sequence shrinking (fewer frames) also gets its ``scale`` parameter times the frame ratio
        (new frames / old frames, exact, so that the circuit's ``round(frames / scale)`` is the full-size
        frame count): the same sections, each shortened, rather than only the first few (see
        :mod:`scenes.circuits`). Grown, a circuit gets more sections, and its ``scale`` goes up to 1 at most.
        """
        check_scale(scale)
        scale = float(scale)
        if scale == 1.0:
            return self
        circuits = circuit_names()
        seqs = []
        for s in self.sequences:
            frames = max(MIN_SEQUENCE_FRAMES, int(round(s.frames * scale)))
            params = s.params
            if s.scene in circuits and (frames < s.frames or "scale" in params):
                factor = float(params.get("scale", 1.0)) * frames / s.frames
                params = {**params, "scale": min(1.0, factor)}
            seqs.append(replace(s, frames=frames, params=params))
        _warn_floor(self, scale, sum(s.frames for s in seqs))
        return replace(self, sequences=tuple(seqs))


#: The fewest frames a scaled sequence keeps (the floor of :meth:`DatasetSpec.scaled`).
MIN_SEQUENCE_FRAMES = 1


def _warn_floor(spec: DatasetSpec, scale: float, total: int) -> None:
    """Warn (:class:`SlamfdWarning`) when ``scale`` would leave some sequences of ``spec`` below the floor
    of :data:`MIN_SEQUENCE_FRAMES` frames, naming the floor and the frames the dataset keeps."""
    import warnings

    from slamfd.core.errors import SlamfdWarning

    clamped = sum(1 for s in spec.sequences if int(round(s.frames * scale)) < MIN_SEQUENCE_FRAMES)
    if not clamped:
        return
    n = len(spec.sequences)
    warnings.warn(
        f"scale {scale:g}: {clamped} of {n} sequence{'s' if n != 1 else ''} would get fewer than "
        f"{MIN_SEQUENCE_FRAMES} frame; each keeps the floor of {MIN_SEQUENCE_FRAMES} frame a sequence, so "
        f"the dataset has {total} frames, not {scale * spec.total_frames:.3g}: a smaller scale gives no "
        f"smaller dataset",
        SlamfdWarning,
        stacklevel=3,
    )


#: The most frames a dataset may have (10**7: about 9 days at 12.5 Hz). More is refused before anything is
#: planned or allocated, with an estimate of the bytes it would take.
MAX_FRAMES = 10**7


def check_size(spec: DatasetSpec) -> DatasetSpec:
    """Return ``spec``, or refuse one of more than :data:`MAX_FRAMES` frames with a :class:`SpecError`
    naming the frames and an estimate of the bytes (every beam of every sensor one return)."""
    total = spec.total_frames
    if total <= MAX_FRAMES:
        return spec
    from scenes.rig import Rig
    from scenes.sensor import LuxConfig
    from slamfd.core.dataset import BEAM_COLUMNS, FRAME_COLUMNS

    def row_bytes(columns) -> int:
        return sum(dtype.itemsize * int(np.prod(shape)) for dtype, shape in columns.values())

    frame_bytes, return_bytes = row_bytes(FRAME_COLUMNS), row_bytes(BEAM_COLUMNS)
    estimate = 0.0
    for seq in spec.sequences:
        try:
            block = seq.sensor_block(None, spec.source)
            rig = Rig.from_dict(block, spec.source)
            returns = LuxConfig.from_dict(block, spec.source).beam_count() * rig.n
        except SlamfdError:
            returns = LuxConfig().beam_count() * 5
        estimate += seq.frames * (frame_bytes + returns * return_bytes)
    raise SpecError(
        f"{spec.source}: {total} frames would take about {estimate:.2g} bytes ({frame_bytes} B a frame and "
        f"{return_bytes} B a return); slamfd generates at most {MAX_FRAMES} frames a dataset"
    )


def check_scale(scale) -> float:
    """The frame-count factor ``scale`` as a float; a :class:`SpecError` when it is not a number > 0 (the
    error names the scale, not the spec: the scale comes from the caller, ``--scale`` on the command line)."""
    try:
        value = float(scale)
    except (TypeError, ValueError):
        raise SpecError(f"scale: must be > 0 (the frame-count factor, --scale), but was {scale!r}") from None
    if not np.isfinite(value) or value <= 0:
        raise SpecError(f"scale: must be > 0 (the frame-count factor, --scale), but was {scale!r}")
    return value


def load_spec(
    spec_or_preset, seed: int | None = None, scale: float = 1.0, noise_seed: int | None = None
) -> DatasetSpec:
    """Load a spec file or a preset name into a :class:`DatasetSpec`.

    Parameters
    ----------
    spec_or_preset : a path to a spec YAML file, a preset name (see :func:`presets`), or a dict already
        parsed (then scene paths are relative to the working directory).
    seed : the dataset seed; overrides the spec's ``seed`` (default 0).
    scale : frame-count factor, > 0 (each sequence keeps at least one frame; a circuit keeps all its
        sections, each shortened: :meth:`DatasetSpec.scaled`).
    noise_seed : the noise draw over the same worlds; overrides the spec's ``noise_seed`` (default none,
        see :class:`DatasetSpec`).

    Raises
    ------
    SpecError
        One line naming the file, key and value of the first problem.
    """
    check_scale(scale)
    if isinstance(spec_or_preset, DatasetSpec):
        spec = spec_or_preset if seed is None else _reseed(spec_or_preset, seed)
        if noise_seed is not None:
            spec = _renoise(spec, noise_seed)
        return check_size(spec.scaled(scale))
    if isinstance(spec_or_preset, dict):
        return check_size(parse_spec(spec_or_preset, "<spec>", Path.cwd(), seed, noise_seed).scaled(scale))
    text = str(spec_or_preset)
    path = Path(text)
    if path.is_dir():
        raise SpecError(f"{text}: is a directory, not a spec file")
    if not path.is_file():
        if text in presets():
            path = PRESET_DIR / f"{text}.yaml"
        elif path.suffix in (".yaml", ".yml") or path.parent != Path("."):
            raise SpecError(f"{text}: no such spec file")
        else:
            raise SpecError(
                f"{text!r} is neither a spec file nor a preset; {did_you_mean(text, presets())}"
                f"presets: {', '.join(presets())}"
            )
    source = f"preset:{path.stem}" if path.parent == PRESET_DIR else str(path)
    try:
        doc = yamlload.load(path.read_text())
    except yaml.YAMLError as err:
        line = str(err).replace("\n", " ")
        raise SpecError(f"{source}: not valid YAML: {line}") from None
    return check_size(parse_spec(doc, source, path.resolve().parent, seed, noise_seed).scaled(scale))


def _reseed(spec: DatasetSpec, seed: int) -> DatasetSpec:
    return parse_spec(spec.to_dict() | {"seed": seed}, spec.source, Path.cwd(), None)


def _renoise(spec: DatasetSpec, noise_seed: int) -> DatasetSpec:
    problem = seed_problem(noise_seed)
    if problem:
        raise _err(spec.source, "noise_seed", noise_seed, problem)
    seqs = tuple(replace(s, noise_seed=int(noise_seed)) for s in spec.sequences)
    return replace(spec, noise_seed=int(noise_seed), sequences=seqs)


def parse_spec(
    doc, source: str, base_dir: Path, seed: int | None = None, noise_seed: int | None = None
) -> DatasetSpec:
    """Validate a parsed spec document; see :func:`load_spec`."""
    if not isinstance(doc, dict):
        raise _err(source, "<root>", type(doc).__name__, "a spec must be a mapping")
    for key in doc:
        if key not in _TOP_KEYS:
            raise _err(
                source,
                str(key),
                doc[key],
                f"unknown key ({did_you_mean(key, _TOP_KEYS)}valid: {', '.join(_TOP_KEYS)})",
            )
    name = doc.get("name", Path(source).stem)
    if not isinstance(name, str) or not name:
        raise _err(source, "name", name, "must be a non-empty string")
    if seed is None:
        seed = doc.get("seed", 0)
    if seed_problem(seed):
        raise _err(source, "seed", seed, seed_problem(seed))
    if noise_seed is None:
        noise_seed = doc.get("noise_seed")
    if noise_seed is not None and seed_problem(noise_seed):
        raise _err(source, "noise_seed", noise_seed, seed_problem(noise_seed))
    noise_seed = None if noise_seed is None else int(noise_seed)
    seqs = doc.get("sequences")
    if not isinstance(seqs, list) or not seqs:
        raise _err(source, "sequences", seqs, "must be a non-empty list")
    derived = np.random.SeedSequence(int(seed)).spawn(len(seqs))
    families = valid_families()
    out, blocks = [], []
    for i, entry in enumerate(seqs):
        seq, block = _parse_sequence(
            entry, f"sequences[{i}]", source, base_dir, families, int(derived[i].generate_state(1)[0])
        )
        out.append(seq if noise_seed is None else replace(seq, noise_seed=noise_seed))
        blocks.append(block)
    _check_unique_names(out, source)
    _check_one_rig(blocks, out, source)
    rule = doc.get("label_rule", {}) or {}
    if not isinstance(rule, dict):
        raise _err(source, "label_rule", rule, "must be a mapping of thresholds")
    parse_rule(rule, f"{source}: label_rule")
    desc = doc.get("description", "")
    return DatasetSpec(
        name=name,
        seed=int(seed),
        sequences=tuple(out),
        label_rule=rule,
        source=source,
        description=str(desc or ""),
        noise_seed=noise_seed,
    )


def _parse_sequence(entry, path: str, source: str, base_dir: Path, families, derived_seed: int):
    """One ``sequences`` entry as a :class:`SequenceSpec` and its sensor block; SpecError naming the key."""
    if not isinstance(entry, dict):
        raise _err(source, path, entry, "must be a mapping with 'scene' and 'frames'")
    for key in entry:
        if key not in _SEQ_KEYS:
            raise _err(
                source,
                f"{path}.{key}",
                entry[key],
                f"unknown key ({did_you_mean(key, _SEQ_KEYS)}valid: {', '.join(_SEQ_KEYS)})",
            )
    scene, scene_obj, base = _resolve_scene(entry, path, source, base_dir, families)
    frames = _sequence_frames(entry, scene, path, source, families)
    seed = entry.get("seed", derived_seed)
    if seed_problem(seed):
        raise _err(source, f"{path}.seed", seed, seed_problem(seed))
    params = entry.get("params", {}) or {}
    if not isinstance(params, dict):
        raise _err(source, f"{path}.params", params, "must be a mapping of family parameters")
    if params and scene not in families:
        raise _err(source, f"{path}.params", params, "only a scene family takes params, not a scene file")
    _check_params(scene, params, f"{path}.params", source)
    split = entry.get("split", "") or ""
    if split not in SPLITS:
        raise _err(source, f"{path}.split", split, "must be 'train', 'test' or empty")
    name = entry.get("name", "") or ""
    if not isinstance(name, str):
        raise _err(source, f"{path}.name", name, "must be a string")
    sensor, platform = entry.get("sensor"), entry.get("platform")
    from scenes.profiles import sequence_sensor

    block = sequence_sensor(sensor, platform, base, source, path)  # SpecError: file, key path and value
    if scene_obj is not None:
        _check_route(scene_obj, frames, block, f"{path}.frames", source)
    seq = SequenceSpec(
        scene=scene,
        frames=frames,
        seed=int(seed),
        params=dict(params),
        split=split,
        name=name,
        sensor=_plain(sensor),
        platform=_plain(platform),
    )
    return seq, block


def _resolve_scene(entry: dict, path: str, source: str, base_dir: Path, families):
    """A sequence's ``scene``: a family name as it is, or a scene file's resolved path, with the checked
    scene and its sensor block (:func:`_check_scene_file`); ``(scene, scene or None, block)``."""
    scene = entry.get("scene")
    if not isinstance(scene, str) or not scene:
        raise _err(source, f"{path}.scene", scene, "must be a family name or a scene file")
    if scene in families:
        return scene, None, {}
    candidate = Path(scene)
    if not candidate.is_absolute():
        candidate = base_dir / candidate
    if candidate.suffix in (".yaml", ".yml") and candidate.is_file():
        scene = str(candidate.resolve())
        scene_obj, base = _check_scene_file(scene)
        return scene, scene_obj, base
    if candidate.is_dir():
        raise _err(source, f"{path}.scene", scene, f"is a directory ({candidate}), not a scene file")
    if candidate.suffix in (".yaml", ".yml"):
        raise _err(source, f"{path}.scene", entry["scene"], f"no such scene file ({candidate})")
    if candidate.is_file():
        raise _err(
            source,
            f"{path}.scene",
            scene,
            f"is not a scene file ({candidate}: a scene file ends in .yaml)",
        )
    raise _err(
        source,
        f"{path}.scene",
        scene,
        f"unknown scene family ({did_you_mean(scene, families)}valid: {', '.join(families)}; "
        f"or a scene .yaml file)",
    )


def _sequence_frames(entry: dict, scene: str, path: str, source: str, families) -> int:
    """A sequence's ``frames``, a positive integer; a scene file's own trajectory length when left out."""
    if "frames" not in entry and scene not in families:  # a scene file: its own trajectory's length
        from scenes.yamlio import load_scene

        frames = load_scene(scene).trajectory.frames
    elif "frames" not in entry:
        raise SpecError(
            f"{source}: {path}.frames: is required for a family (the number of frames to "
            f"simulate, a positive integer); a scene file's own trajectory.frames is taken "
            f"when it is left out"
        )
    else:
        frames = entry["frames"]
    if isinstance(frames, bool) or not isinstance(frames, (int, np.integer)) or frames <= 0:
        raise _err(source, f"{path}.frames", frames, "must be a positive integer")
    return int(frames)


def _check_unique_names(seqs: list[SequenceSpec], source: str) -> None:
    """Refuse two sequences given the same ``name:`` (their rows of ``/sequences`` could not be told apart);
    unnamed sequences are named after their scene and may repeat it."""
    seen: dict[str, int] = {}
    for i, s in enumerate(seqs):
        if not s.name:
            continue
        if s.name in seen:
            raise _err(
                source,
                f"sequences[{i}].name",
                s.name,
                f"the name of sequences[{seen[s.name]}] already; sequence names must be unique",
            )
        seen[s.name] = i


def _check_one_rig(blocks: list[dict], seqs: list[SequenceSpec], source: str) -> None:
    """A dataset has one ``/sensors`` rig: refuse a spec whose sequences would be seen by different mounts
    or scan patterns (:data:`SCAN_PATTERN`), the scene files' own ``sensor:`` blocks included, rather
    than a dataset stored with the first sequence's rig. Noise, rate and odometry may differ."""
    from scenes.rig import SCAN_PATTERN, Rig, describe_rig
    from scenes.sensor import LuxConfig

    def pattern(block):
        config = LuxConfig.from_dict(block, source)
        return Rig.from_dict(block, source), {k: float(getattr(config, k)) for k in SCAN_PATTERN}

    first, first_scan = pattern(blocks[0])
    for i, block in enumerate(blocks[1:], start=1):
        rig, scan = pattern(block)
        same = rig.mounts.shape == first.mounts.shape and np.allclose(rig.mounts, first.mounts)
        if not same or scan != first_scan:
            where = "sensor" if seqs[i].sensor is not None or seqs[i].platform is not None else "scene"
            this, that = (
                describe_rig({"sensors": rig.n, **scan}),
                describe_rig({"sensors": first.n, **first_scan}),
            )
            raise _err(
                source,
                f"sequences[{i}].{where}",
                seqs[i].sensor if where == "sensor" else seqs[i].scene,
                f"is seen by another rig ({this}) than sequences[0] ({that}); a dataset holds one rig "
                f"(/sensors): give every sequence the same sensor, or generate them as separate datasets",
            )


def _plain(value):
    """A parsed YAML value as plain dicts and lists with string keys."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def _check_scene_file(path: str):
    """Load a scene file and check its ``sensor:`` block now, so a bad file fails the spec, not a worker;
    returns the scene and that block."""
    from scenes.yamlio import load_scene

    from .simulate import Simulator

    scene = load_scene(path)
    Simulator(scene)  # SceneError names the file, the key path and the value
    return scene, dict(scene.sensor or {})


def _check_route(scene, frames: int, block: dict, path: str, source: str) -> None:
    """Refuse more frames than a scene file's waypoint route holds at the sequence's sensor rate (the
    simulator would refuse them in a worker)."""
    from scenes.sensor import LuxConfig

    period = LuxConfig.from_dict(block or None, source, path).period
    have = scene.trajectory.route_frames(period)
    if have is not None and frames > have:
        traj = scene.trajectory
        raise _err(
            source,
            path,
            frames,
            f"the route of {Path(scene.source or scene.name).name} "
            f"({traj.length:.1f} m at {traj.speed:g} m/s, one frame every "
            f"{period:g} s) holds only {have} frames",
        )


def _check_params(family: str, params: dict, path: str, source: str) -> None:
    """Check family parameters against the family's ParamSpec (names and values), naming the bad one."""
    from scenes.registry import FAMILIES
    from slamfd.core.errors import SceneError

    entry = FAMILIES.get(family)
    if entry is None:
        return
    spec = entry.spec
    known = {p.name: p for p in spec.params}
    for key, value in params.items():
        if key not in known:
            raise _err(
                source,
                f"{path}.{key}",
                value,
                f"unknown parameter of {family} ({did_you_mean(key, known)}valid: {', '.join(known)})",
            )
        try:
            known[key].check(value, family)
        except SceneError as err:
            problem = str(err).split(": ")[-1].rsplit(", but was", 1)[0]
            raise _err(source, f"{path}.{key}", value, problem) from None


# ------------------------------------------------------------------------------------------ label rules


def parse_rule(d: dict, source: str):
    """Validate a label-rule dict into a :class:`slamfd.core.labelrule.LabelRule` (SpecError when bad)."""
    from simulator.labels import LabelRule

    return LabelRule.from_dict(d, source)


def read_rule_file(path) -> dict:
    """The thresholds of a label rule YAML file as a mapping (the rule mapping, or a spec-like
    ``{label_rule: {...}}``), validated; refuses a file that gives no threshold at all."""
    path = Path(path)
    if not path.is_file():
        raise SpecError(f"{path}: no such label rule file")
    try:
        doc = yamlload.load(path.read_text())
    except yaml.YAMLError as err:
        raise SpecError(f"{path}: not valid YAML: {str(err).splitlines()[0]}") from None
    if isinstance(doc, dict) and list(doc) == ["label_rule"]:
        doc = doc["label_rule"]
    if not doc:
        from simulator.labels import LabelRule

        keys = ", ".join(f.name for f in fields(LabelRule))
        raise SpecError(f"{path}: empty label rule: give at least one threshold ({keys})")
    parse_rule(doc, str(path))
    return dict(doc)


def load_rule_file(path):
    """Load a label rule YAML file into a :class:`slamfd.core.labelrule.LabelRule`; thresholds it does not
    give keep the package defaults (see :func:`read_rule_file`)."""
    return parse_rule(read_rule_file(path), str(path))
