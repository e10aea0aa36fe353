"""Shared setup: one torch thread (faster on two cores, and deterministic)."""

import torch

torch.set_num_threads(1)
