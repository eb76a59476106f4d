"""Fractal terrain strips with ripples and pebbles (docs/simulator.md section 3).

A strip is a regular grid of heights ``h[i, j]`` at ``x_i = i * spacing`` (along
the travel direction) and ``y_j = (j - (ny - 1) / 2) * spacing`` (across), in
metres above the slope plane, with zero mean. It is the sum of

* fractional Brownian motion by spectral synthesis: Fourier amplitudes
  ``|k|^-(H + 1)`` with random phases, rescaled to a drawn RMS;
* an asymmetric ripple train ``A (sin phi + 0.25 sin 2 phi)``,
  ``phi = 2 pi (x cos psi + y sin psi) / lambda + phi_0``;
* a Poisson number of Gaussian pebbles ``h_p exp(-d^2 / (2 (R / 2)^2))``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from wheelgp.contract import HEIGHT_MAP_EXTENT_M, HEIGHT_MAP_SIDE

#: Node spacing of the terrain grid and of the height map, metres (0.15 m / 64).
NODE_SPACING = HEIGHT_MAP_EXTENT_M / HEIGHT_MAP_SIDE
#: Strip size in nodes: 0.75 m long, 0.225 m wide, i.e. longer and wider than the window.
STRIP_NODES_X = 320
STRIP_NODES_Y = 96


@dataclass(frozen=True)
class TerrainParameters:
    """Drawn shape parameters of one strip (all lengths in metres)."""

    hurst: float
    fbm_rms: float
    ripple_wavelength: float
    ripple_amplitude: float
    ripple_heading: float
    ripple_phase: float
    n_pebbles: int


def sample_terrain_parameters(rng: np.random.Generator) -> TerrainParameters:
    """Draw strip parameters: H ~ U(0.6, 0.9), RMS ~ U(1, 3) mm, ripples, Poisson(4) pebbles."""
    return TerrainParameters(
        hurst=float(rng.uniform(0.6, 0.9)),
        fbm_rms=float(rng.uniform(1e-3, 3e-3)),
        ripple_wavelength=float(rng.uniform(0.02, 0.06)),
        ripple_amplitude=float(rng.uniform(0.0, 3e-3)),
        ripple_heading=float(rng.normal(0.0, 0.3)),
        ripple_phase=float(rng.uniform(0.0, 2 * np.pi)),
        n_pebbles=int(rng.poisson(4.0)),
    )


@lru_cache(maxsize=4)
def _log_wavenumber(nx: int, ny: int, spacing: float) -> np.ndarray:
    """``log |k|`` on the half-spectrum grid of ``irfft2``; ``-inf`` drops the mean."""
    kx = np.fft.fftfreq(nx, d=spacing)
    ky = np.fft.rfftfreq(ny, d=spacing)
    k = np.hypot(kx[:, None], ky[None, :])
    k[0, 0] = np.inf
    out = np.log(k)
    out.flags.writeable = False
    return out


def terrain_strip(
    params: TerrainParameters,
    rng: np.random.Generator,
    nx: int = STRIP_NODES_X,
    ny: int = STRIP_NODES_Y,
    spacing: float = NODE_SPACING,
) -> np.ndarray:
    """Synthesise one zero-mean strip of shape ``(nx, ny)`` in metres.

    ``rng`` supplies the random phases and the pebble positions; ``params``
    the drawn shape. Everything is float64 and deterministic given both.
    """
    amplitude = np.exp(-(params.hurst + 1.0) * _log_wavenumber(nx, ny, spacing))
    shape = amplitude.shape
    coeffs = (rng.standard_normal(shape) + 1j * rng.standard_normal(shape)) * amplitude
    fbm = np.fft.irfft2(coeffs, s=(nx, ny))
    fbm -= fbm.mean()
    fbm *= params.fbm_rms / fbm.std()

    x = np.arange(nx) * spacing
    y = (np.arange(ny) - (ny - 1) / 2) * spacing
    # The ripple phase and the pebbles are separable in x and y: outer products
    # of 1-D factors are exact and far cheaper than 2-D transcendental calls.
    wavenumber = 2 * np.pi / params.ripple_wavelength
    ax = wavenumber * np.cos(params.ripple_heading) * x + params.ripple_phase
    ay = wavenumber * np.sin(params.ripple_heading) * y
    sin1 = np.outer(np.sin(ax), np.cos(ay)) + np.outer(np.cos(ax), np.sin(ay))
    sin2 = np.outer(np.sin(2 * ax), np.cos(2 * ay)) + np.outer(np.cos(2 * ax), np.sin(2 * ay))
    ripples = params.ripple_amplitude * (sin1 + 0.25 * sin2)

    pebbles = np.zeros((nx, ny))
    for _ in range(params.n_pebbles):
        cx = rng.uniform(0.0, nx * spacing)
        cy = rng.uniform(y[0], y[-1])
        radius = rng.uniform(4e-3, 12e-3)
        height = rng.uniform(2e-3, 8e-3)
        width2 = 2 * (radius / 2) ** 2
        pebbles += height * np.outer(
            np.exp(-((x - cx) ** 2) / width2), np.exp(-((y - cy) ** 2) / width2)
        )

    strip = fbm + ripples + pebbles
    return strip - strip.mean()
