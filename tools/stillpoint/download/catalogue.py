"""The public sequences researchers use for SLAM in dynamic scenes, with their official URLs.

None of these publishers lists checksums (TUM, Bonn, ETH ASL, KITTI give sizes on their pages at
most), so an entry's `sha256` is empty and `stillpoint dataset get` records the checksum and size
of the first download in a registry (download/registry.py) and checks every later one against it.
A lab with a mirror writes its own catalogue file (`--catalogue`, the same fields in YAML).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from stillpoint.errors import StillpointError
from stillpoint.io.yaml_files import load_yaml

TUM_URL = "https://cvg.cit.tum.de/rgbd/dataset/freiburg{n}/rgbd_dataset_freiburg{n}_{seq}.tgz"
BONN_URL = "https://www.ipb.uni-bonn.de/html/projects/rgbd_dynamic2019/rgbd_bonn_{seq}.zip"
EUROC_URL = "http://robotics.ethz.ch/~asl-datasets/ijrr_euroc_mav_dataset/{room}/{seq}/{seq}.zip"
KITTI_URL = "https://s3.eu-central-1.amazonaws.com/avg-kitti/{archive}.zip"

TUM_SEQUENCES = {
    1: ("360", "desk", "desk2", "floor", "plant", "room", "rpy", "teddy", "xyz"),
    2: ("xyz", "rpy", "desk", "desk_with_person", "large_with_loop", "large_no_loop", "pioneer_360"),
    3: (
        "long_office_household",
        "sitting_static",
        "sitting_xyz",
        "sitting_halfsphere",
        "sitting_rpy",
        "walking_static",
        "walking_xyz",
        "walking_halfsphere",
        "walking_rpy",
        "structure_texture_far",
        "structure_texture_near",
    ),
}
BONN_SEQUENCES = (  # the 24 dynamic sequences, then the 2 static ones
    "balloon", "balloon2", "balloon_tracking", "balloon_tracking2", "crowd", "crowd2", "crowd3",
    "kidnapping_box", "kidnapping_box2", "moving_nonobstructing_box", "moving_nonobstructing_box2",
    "moving_obstructing_box", "moving_obstructing_box2", "person_tracking", "person_tracking2",
    "placing_nonobstructing_box", "placing_nonobstructing_box2", "placing_nonobstructing_box3",
    "placing_obstructing_box", "removing_nonobstructing_box", "removing_nonobstructing_box2",
    "removing_obstructing_box", "synchronous", "synchronous2", "static", "static_close_far",
)  # fmt: skip
EUROC_SEQUENCES = {
    "machine_hall": ("MH_01_easy", "MH_02_easy", "MH_03_medium", "MH_04_difficult", "MH_05_difficult"),
    "vicon_room1": ("V1_01_easy", "V1_02_medium", "V1_03_difficult"),
    "vicon_room2": ("V2_01_easy", "V2_02_medium", "V2_03_difficult"),
}


@dataclass(frozen=True)
class Entry:
    name: str  # e.g. tum/fr1_rpy
    url: str
    config: str  # the config to run it with: a file in configs/, or an absolute path
    dataset: str = ""  # the dataset folder inside the extracted archive ("": its single top folder)
    sha256: str = ""  # published checksum; "" when the publisher gives none (recorded at first download)
    size: int = 0  # published size in bytes; 0 when unknown
    note: str = ""

    @property
    def archive_name(self) -> str:
        return self.url.rstrip("/").rsplit("/", 1)[-1]


def _builtin() -> list[Entry]:
    entries = []
    for n, sequences in TUM_SEQUENCES.items():
        for seq in sequences:
            entries.append(Entry(f"tum/fr{n}_{seq}", TUM_URL.format(n=n, seq=seq), f"tum_fr{n}.yaml"))
    for seq in BONN_SEQUENCES:
        note = "static scene" if seq.startswith("static") else ""
        entries.append(Entry(f"bonn/{seq}", BONN_URL.format(seq=seq), "bonn.yaml", note=note))
    for room, sequences in EUROC_SEQUENCES.items():
        for seq in sequences:
            entries.append(Entry(f"euroc/{seq}", EUROC_URL.format(room=room, seq=seq), "euroc.yaml"))
    kitti_note = "all 22 sequences in one ~22 GB archive; run one with --dataset OUT/dataset/sequences/NN"
    entries.append(
        Entry(
            "kitti/odometry_gray",
            KITTI_URL.format(archive="data_odometry_gray"),
            "kitti_00-02.yaml",
            dataset="dataset/sequences/00",
            note=kitti_note + " (configs: kitti_00-02, kitti_03, kitti_04-12)",
        )
    )
    entries.append(
        Entry(
            "kitti/odometry_poses",
            KITTI_URL.format(archive="data_odometry_poses"),
            "",
            note="ground truth of sequences 00-10 (poses/NN.txt)",
        )
    )
    return entries


def load_catalogue(path: Path | None = None) -> dict[str, Entry]:
    """The built-in catalogue, or the entries of a catalogue file (a YAML list of Entry fields)."""
    if path is None:
        return {entry.name: entry for entry in _builtin()}
    path = Path(path)
    rows = load_yaml(path, "catalogue file (--catalogue)")
    if not isinstance(rows, list):
        raise StillpointError(f"--catalogue {path}: expected a list of entries (name, url, config, ...)")
    entries = {}
    fields = set(Entry.__dataclass_fields__)
    for index, row in enumerate(rows):
        if not isinstance(row, dict) or not {"name", "url"} <= set(row) or set(row) - fields:
            raise StillpointError(
                f"--catalogue {path}: entry {index + 1} needs name and url and may have "
                f"{', '.join(sorted(fields - {'name', 'url'}))}; got {row!r}"
            )
        entries[row["name"]] = Entry(**{"config": "", **row})
    return entries
