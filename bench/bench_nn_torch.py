#!/usr/bin/python3
"""PyTorch twin of bench/bench_nn.cpp: the same models, shapes, passes and flop counts in float32
on the CPU with 2 threads (--threads), so that bench/run_nn_bench.sh can put the two side by side.

    /usr/bin/python3 bench/bench_nn_torch.py [--repeats N] [--pointnet-batch B] [--only M] [--threads N] [--tsv]

(Debian's /usr/bin/python3 has python3-torch.) Prints which BLAS and allocator PyTorch runs on
(torch.__config__.show() and the libraries mapped into this process), then one row per model and
pass: ms per call (median of --repeats runs after one warm-up) and GFLOP/s of the matrix
products (backward counted as twice the forward). Asserts nothing.

Passes: "forward (inference)" is eval mode under torch.no_grad() (PyTorch 1.13 may then take its
fused transformer fast path); "forward+backward" is train mode (dropout 0) with gradients into the
parameters from a fixed upstream gradient, the inputs taking none.
"""

import argparse
import re
import statistics
import time

import torch


def median_seconds(repeats, f):
    f()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        f()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def pointnet_flops(points, width_in, width, depth):
    return 2 * points * (width_in * width + (depth - 1) * width * width)


def attention_flops(B, Lq, Lk, d):
    return 2 * B * (Lq * d * d + 2 * Lk * d * d + Lq * d * d) + 2 * (2 * B * Lq * Lk * d)


def feed_forward_flops(B, L, d, F):
    return 2 * (2 * B * L * d * F)


def alignment_mask(n, prefix=1):
    """nn::alignment_mask: query i may attend to keys j < prefix and j == i (True = blocked)."""
    j = torch.arange(n)
    return ~((j[None, :] < prefix) | (j[None, :] == j[:, None]))


def libraries():
    """The BLAS, OpenMP, oneDNN and allocator libraries mapped into this process."""
    pattern = re.compile(r"blas|lapack|mkl|dnnl|omp|malloc", re.I)
    found = []
    with open("/proc/self/maps") as maps:
        for line in maps:
            parts = line.split()
            if len(parts) >= 6 and pattern.search(parts[-1]) and parts[-1] not in found:
                found.append(parts[-1])
    return found


class Table:
    def __init__(self, tsv):
        self.tsv = tsv
        if not tsv:
            print("%-40s %-22s %10s %10s" % ("model", "pass", "ms/call", "GFLOP/s"))

    def add(self, model, pass_name, seconds, flops):
        if self.tsv:
            print("%s\t%s\t%.3f\t%.2f" % (model, pass_name, seconds * 1e3, flops / seconds * 1e-9), flush=True)
        else:
            print("%-40s %-22s %10.2f %10.1f" % (model, pass_name, seconds * 1e3, flops / seconds * 1e-9), flush=True)


def time_model(table, name, module, forward, forward_flops, repeats):
    module.eval()

    def infer():
        with torch.no_grad():
            forward()

    table.add(name, "forward (inference)", median_seconds(repeats, infer), forward_flops)

    module.train()
    with torch.no_grad():
        upstream = torch.randn(forward().shape, generator=torch.Generator().manual_seed(7))

    def train():
        module.zero_grad(set_to_none=True)
        forward().backward(upstream)

    table.add(name, "forward+backward", median_seconds(repeats, train), 3 * forward_flops)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--pointnet-batch", type=int, default=16)
    parser.add_argument("--only", choices=["pointnet", "encoder", "decoder"])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--tsv", action="store_true")
    args = parser.parse_args()

    torch.set_num_threads(args.threads)
    torch.manual_seed(1)
    # The BLAS is bound at the first product; do one so /proc/self/maps shows it.
    torch.ones(64, 64) @ torch.ones(64, 64)
    prefix = "# " if args.tsv else ""
    config = torch.__config__.show()
    blas = re.search(r"BLAS_INFO=([^,]*)", config)
    print("%storch %s, %d threads, BLAS_INFO=%s, MKL-DNN: %s, parallel: %s" % (
        prefix, torch.__version__, torch.get_num_threads(), blas.group(1) if blas else "?",
        torch.backends.mkldnn.is_available(), torch.__config__.parallel_info().splitlines()[-1].strip()))
    print("%slibraries loaded: %s" % (prefix, ", ".join(libraries())))
    print("%smedians of %d runs after a warm-up" % (prefix, args.repeats))
    table = Table(args.tsv)

    if args.only in (None, "pointnet"):
        frames, sensors, points, width_in, width, depth = 30, 48, 60, 23, 256, 6
        layers = []
        for i in range(depth):
            layers += [torch.nn.Linear(width_in if i == 0 else width, width), torch.nn.ReLU()]
        mlp = torch.nn.Sequential(*layers)
        x = torch.randn(args.pointnet_batch, frames, sensors, points, width_in)
        flops = pointnet_flops(x.numel() // width_in, width_in, width, depth)
        time_model(table, "PointNet [%d,30,48,60,23] w256 x6" % args.pointnet_batch, mlp,
                   lambda: mlp(x).amax(dim=-2), flops, args.repeats)

    B, L, d, heads, ff, n_layers = 16, 31, 256, 4, 256, 8
    if args.only in (None, "encoder"):
        layer = torch.nn.TransformerEncoderLayer(d, heads, dim_feedforward=ff, dropout=0.0, batch_first=True)
        encoder = torch.nn.TransformerEncoder(layer, n_layers, enable_nested_tensor=False)
        x = torch.randn(B, L, d)
        flops = n_layers * (attention_flops(B, L, L, d) + feed_forward_flops(B, L, d, ff))
        time_model(table, "TransformerEncoder 8L d256 [16,31]", encoder, lambda: encoder(x), flops, args.repeats)
    if args.only in (None, "decoder"):
        layer = torch.nn.TransformerDecoderLayer(d, heads, dim_feedforward=ff, dropout=0.0, batch_first=True)
        decoder = torch.nn.TransformerDecoder(layer, n_layers)
        x, memory, mask = torch.randn(B, L, d), torch.randn(B, L, d), alignment_mask(L, 1)
        flops = n_layers * (2 * attention_flops(B, L, L, d) + feed_forward_flops(B, L, d, ff))
        time_model(table, "TransformerDecoder 8L d256 [16,31]", decoder,
                   lambda: decoder(x, memory, memory_mask=mask), flops, args.repeats)


if __name__ == "__main__":
    main()
