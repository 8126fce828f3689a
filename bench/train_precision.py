"""One LoRA training step of SmolLM2-135M in fp32 and in bf16 autocast on this CPU.

Each precision runs ``--steps`` optimizer steps exactly as ``covillm finetune local`` does (one
generated example a step, the system prompt's keys/values cached, rank 8 on every projection);
the first step (one-time warm-up) is left out of the median. Printed: the CPU's model and its
AVX512/AMX flags, what ``--precision auto`` picks, and per precision the median wall and CPU
seconds of a step (CPU time is what the process itself used, so it means something on a shared
machine too) and the bf16/fp32 ratio.

    python bench/train_precision.py --steps 3 --threads 1
"""

from __future__ import annotations

import argparse
import time

from covillm.finetune import dataset as ds
from covillm.finetune import lora
from covillm.finetune import precision as prec


def steps(precision: str, n: int, threads: int) -> tuple[list[float], list[float]]:
    import torch

    torch.manual_seed(0)
    lora.set_threads(threads)
    model, tok = lora.load_base()
    rows = [{"messages": ex.messages} for ex in ds.build_dataset(n, 0)]
    encoded = [lora.encode_example(tok, r["messages"]) for r in rows]
    cfg = lora.TrainConfig(rank=8, alpha=16, precision=precision)
    model = lora.lora_model(model, cfg)
    prefix = lora.PrefixCache(model, tok, rows[0]["messages"][0]["content"])
    params = [p for p in model.parameters() if p.requires_grad]
    opt = torch.optim.AdamW(params, lr=1e-3)
    model.train()
    wall, cpu = [], []
    for ids, labels in encoded:
        w0, c0 = time.perf_counter(), time.process_time()
        loss = lora.reply_loss(model, ids, labels, prefix, precision == "bf16")
        loss.backward()
        opt.step()
        opt.zero_grad(set_to_none=True)
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
        print(f"  {precision} step {len(wall)}: {wall[-1]:.1f} s wall, {cpu[-1]:.1f} s CPU",
              flush=True)
    return wall, cpu


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=3)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--only", choices=["fp32", "bf16"], default=None)
    args = ap.parse_args(argv)
    import torch

    flags = prec.cpu_flags()
    model = next((ln.split(":", 1)[1].strip() for ln in prec.CPUINFO.read_text().splitlines()
                  if ln.startswith("model name")), "?") if prec.CPUINFO.is_file() else "?"
    shown = sorted(f for f in flags if f.startswith(("avx", "amx")))
    print(f"CPU {model}; flags {' '.join(shown) or '-'}; torch capability "
          f"{torch.backends.cpu.get_cpu_capability()}; auto -> {prec.resolve('auto')}")
    results = {}
    for p in [args.only] if args.only else ["fp32", "bf16"]:
        wall, cpu = steps(p, args.steps, args.threads)
        results[p] = (prec.steady_seconds(wall), prec.steady_seconds(cpu))
    print(f"{'precision':10s} {'wall s/step':>12s} {'CPU s/step':>11s}   ({args.steps} steps, "
          f"first left out, {args.threads} thread(s))")
    for p, (w, c) in results.items():
        print(f"{p:10s} {w:12.1f} {c:11.1f}")
    if len(results) == 2:
        print(f"bf16 / fp32: {results['bf16'][0] / results['fp32'][0]:.1f}x wall, "
              f"{results['bf16'][1] / results['fp32'][1]:.1f}x CPU")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
