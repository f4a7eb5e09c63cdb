"""Copy a study's small outputs into the repository, or back into a study folder.

    python scripts/archive_study.py runs/paper docs/paper_results            # archive
    python scripts/archive_study.py docs/paper_results runs/paper --restore  # to resume

Archive: `results.csv`, `report.md`, `figures/` and, of every finished sample (one with
`summary.json`), the files the analysis reads (summary, contact table and its JSON, test
curves, scene, run log, pictures), never the state files. Restore copies those sample
folders back, so `reproduce_paper.py` with the same options skips them and the analysis
sees them, on a fresh machine.
"""
import argparse
import shutil
from pathlib import Path

SAMPLE_FILES = ("summary.json", "contacts.csv", "contacts.json", "e1_test.csv", "e2_test.csv",
                "stress_strain.csv", "scene.toml", "run.log", "snapshot.png", "stress_strain.png")
STUDY_FILES = ("results.csv", "report.md")


def copy_samples(src, dst):
    done = 0
    for folder in sorted((src / "samples").glob("*/")):
        if not (folder / "summary.json").exists():
            continue
        target = dst / "samples" / folder.name
        target.mkdir(parents=True, exist_ok=True)
        for name in SAMPLE_FILES:
            if (folder / name).exists():
                shutil.copy2(folder / name, target / name)
        done += 1
    return done


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("src", type=Path)
    ap.add_argument("dst", type=Path)
    ap.add_argument("--restore", action="store_true", help="copy sample folders only")
    args = ap.parse_args(argv)
    n = copy_samples(args.src, args.dst)
    if not args.restore:
        for name in STUDY_FILES:
            if (args.src / name).exists():
                shutil.copy2(args.src / name, args.dst / name)
        if (args.src / "figures").is_dir():
            shutil.copytree(args.src / "figures", args.dst / "figures", dirs_exist_ok=True)
    print(f"{n} finished samples copied from {args.src} to {args.dst}")


if __name__ == "__main__":
    main()
