"""The interactive server under load: reply times (training, description, find), and 100 concurrent posts.

    python benchmarks/interactive.py --out outputs/bench_interactive.json

Starts ``python interact.py`` on the synthetic corpus (40 scenes) from an empty model, sends 60 training
posts (the corpus' first 60 utterances, each on its target's segment) one after another while the learner
works through them (median reply time), then 30 description requests (median; how many got a description, and
the first ten), then the next 60 utterances as find requests (median grounding time, and on the scenes with the
most segments; requests with no known word are answered at once and not counted), then 100 training posts
from 100 threads at once, and counts what the log holds and whether any record is there twice. The targets
(300 ms, 1 s, 200 ms) are the baselines of the ratios.
"""

from __future__ import annotations

import argparse
import json
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import httpx

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hydra import compose, initialize_config_dir  # noqa: E402

from lsp_torch.config import data_root  # noqa: E402
from lsp_torch.data.corpus import load_corpus  # noqa: E402
from lsp_torch.io import atomic_write_json  # noqa: E402
from lsp_torch.perception.boxes import iou  # noqa: E402

OVERRIDES = ["data.generator.scenes=40"]


def _cfg():  # type: ignore[no-untyped-def]
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        return compose("interact", overrides=OVERRIDES)


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        port = _port()
        url = f"http://127.0.0.1:{port}"
        data_root(_cfg())  # generate the corpus before the server starts
        proc = subprocess.Popen([sys.executable, "interact.py", *OVERRIDES, f"log_dir={tmp}/log",
                                 f"port={port}", "speak=false"], cwd=ROOT, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)  # fmt: skip
        try:
            for _ in range(600):
                try:
                    httpx.get(f"{url}/api/status", timeout=1)
                    break
                except httpx.HTTPError:
                    time.sleep(0.5)
            client = httpx.Client(timeout=30)
            corpus = load_corpus(data_root(_cfg()))
            order = {sid: i for i, sid in enumerate(corpus.scenes)}
            infos = [client.get(f"{url}/api/scenes/{i}").json() for i in range(40)]
            train_ms = []
            for ex in corpus.examples[:60]:  # the corpus' own utterances, on the segments of their targets
                i = order[ex.scene_id]
                boxes = infos[i]["segments"]
                target = corpus.scenes[ex.scene_id].object(ex.target).bbox
                segment = max(range(len(boxes)), key=lambda k: iou(boxes[k], target))
                t0 = time.perf_counter()
                r = client.post(f"{url}/api/train", json={"scene": i, "segment": segment, "text": ex.text})
                train_ms.append((time.perf_counter() - t0) * 1000)
                r.raise_for_status()
            while client.get(f"{url}/api/status").json()["pending"]:
                time.sleep(0.5)
            describe_ms, described = [], []
            for k in range(30):
                t0 = time.perf_counter()
                r = client.post(f"{url}/api/describe", json={"scene": k % 40, "segment": k % 3})
                describe_ms.append((time.perf_counter() - t0) * 1000)
                r.raise_for_status()
                described.append(r.json()["text"])
            find_ms, find_segments = [], []
            for ex in corpus.examples[60:120]:  # held back from teaching: descriptions to find
                i = order[ex.scene_id]
                t0 = time.perf_counter()
                r = client.post(f"{url}/api/find", json={"scene": i, "text": ex.text})
                if r.status_code == 400:  # no word the model knows yet: answered at once, not a grounding
                    continue
                find_ms.append((time.perf_counter() - t0) * 1000)
                find_segments.append(len(infos[i]["segments"]))
                r.raise_for_status()
            before = len((Path(tmp) / "log" / "interactions.jsonl").read_text().splitlines())

            def post(k: int) -> int:
                with httpx.Client(timeout=60) as c:
                    return c.post(f"{url}/api/train", json={"scene": k % 40, "segment": 0,
                                                            "text": f"the concurrent mug {k}"}).status_code  # fmt: skip

            with ThreadPoolExecutor(100) as pool:
                codes = list(pool.map(post, range(100)))
            records = [json.loads(x) for x in (Path(tmp) / "log" / "interactions.jsonl").read_text().splitlines()]
            new = records[before:]
            texts = [r["text"] for r in new]
        finally:
            proc.kill()
            proc.wait()
    report = {
        "train_reply_ms_median": statistics.median(train_ms),
        "train_reply_ms_max": max(train_ms),
        "describe_ms_median": statistics.median(describe_ms),
        "describe_ms_max": max(describe_ms),
        "described": sum(t is not None for t in described),
        "descriptions": described[:10],
        "train_reply_ratio_to_300ms": statistics.median(train_ms) / 300.0,
        "describe_ratio_to_1s": statistics.median(describe_ms) / 1000.0,
        "ground_ms_median": statistics.median(find_ms),
        "ground_ms_max": max(find_ms),
        "ground_requests": len(find_ms),
        "ground_ms_median_largest_scenes": statistics.median(
            [t for t, n in zip(find_ms, find_segments, strict=True) if n == max(find_segments)]),
        "ground_largest_scene_segments": max(find_segments),
        "ground_ratio_to_200ms": statistics.median(find_ms) / 200.0,
        "concurrent_posts": 100,
        "concurrent_ok": codes.count(200),
        "logged": len(new),
        "duplicates": len(texts) - len(set(texts)) + len(new) - len({r["id"] for r in new}),
    }
    print(json.dumps(report, indent=2))
    if args.out:
        atomic_write_json(args.out, report)


if __name__ == "__main__":
    main()
