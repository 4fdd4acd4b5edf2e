"""Covariance functions (kernels) of thesis section 2.2.3.2, eq. 2.18.

The extracted thesis text lost eq. 2.18; the formulas below are the standard
ones (Rasmussen & Williams 2006, ch. 4) in the thesis' notation. With
``d = ||x - x'||`` the Euclidean distance (thesis §3.3.2), output scale
``sigma_f`` and lengthscale ``sigma_l``:

* squared exponential (2.18a)   k = sigma_f^2 exp(-d^2 / (2 sigma_l^2))
* Matérn, nu in {1/2, 3/2, 5/2} (2.18b), with r = sqrt(2 nu) d / sigma_l:
    nu = 1/2:  k = sigma_f^2 exp(-r)
    nu = 3/2:  k = sigma_f^2 (1 + r) exp(-r)
    nu = 5/2:  k = sigma_f^2 (1 + r + r^2 / 3) exp(-r)
* rational quadratic (2.18c)     k = sigma_f^2 (1 + d^2 / (2 alpha sigma_l^2))^(-alpha)
* periodic (2.18d)               k = sigma_f^2 exp(-2 sin^2(pi d / p) / sigma_l^2) in 1-D

Conventions, and how they map to other code:

* ``sigma_l`` is a *length*: it is exactly gpytorch's ``lengthscale`` for the
  SE, Matérn and RQ kernels. gpytorch's periodic kernel does not square its
  lengthscale, so there ``lengthscale = sigma_l**2``.
* The authors' code divides the squared distance by its "lenscale" directly,
  so its value is ``sigma_l**2``; its "kernel_sigma" multiplies the kernel and
  is ``sigma_f**2``. Use :meth:`StationaryKernel.from_original_code` to carry
  their numbers over.
* The periodic kernel sums ``sin^2`` over input dimensions (MacKay's form, and
  gpytorch's). The thesis' literal form, ``sin^2`` of the Euclidean distance,
  agrees in one dimension but is not positive semi-definite in two or more;
  it is available as ``Periodic(distance="euclidean")``.
* ``RationalQuadratic(alpha=None)`` uses the thesis' alpha = D/2 with D the
  input dimension of the points it is called on.

Every kernel maps ``(n, D)`` and ``(m, D)`` arrays to an ``(n, m)`` matrix;
one-dimensional inputs of shape ``(n,)`` are read as ``n`` points in 1-D.
Kernels compose with ``+`` and ``*`` (with each other and with positive scalars).
"""

from __future__ import annotations

import inspect
import math

import numpy as np

__all__ = [
    "Kernel",
    "StationaryKernel",
    "SquaredExponential",
    "Matern",
    "RationalQuadratic",
    "Periodic",
    "SumKernel",
    "ProductKernel",
    "ScaledKernel",
    "KERNELS",
    "make_kernel",
    "as_points",
    "squared_distances",
]


def as_points(X, name: str = "X") -> np.ndarray:
    """``X`` as a float64 ``(n, D)`` array; ``(n,)`` becomes ``(n, 1)``."""
    arr = np.asarray(X, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2:
        raise ValueError(f"{name} must have shape (n, D) or (n,); got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or inf")
    return arr


def squared_distances(X1: np.ndarray, X2: np.ndarray) -> np.ndarray:
    """Pairwise squared Euclidean distances, ``(n, D), (m, D) -> (n, m)``.

    For up to 16 input dimensions (every movement-parameter space of the
    thesis) the differences are summed per dimension, which is exact: a point's
    distance to itself is exactly 0, so kernels that are not differentiable at
    0 (Matérn 1/2) keep ``k(x, x) = sigma_f^2``. Above that, one matrix
    product (||a||^2 + ||b||^2 - 2 a.b) is used, clipped at 0; its round-off
    near 0 is about 1e-16 * ||a||^2.
    """
    if X1.shape[1] <= 16:
        d2 = np.zeros((X1.shape[0], X2.shape[0]))
        for j in range(X1.shape[1]):
            diff = X1[:, j, None] - X2[None, :, j]
            d2 += diff * diff
        return d2
    sq1 = np.einsum("ij,ij->i", X1, X1)
    sq2 = np.einsum("ij,ij->i", X2, X2)
    d2 = sq1[:, None] + sq2[None, :] - 2.0 * (X1 @ X2.T)
    np.maximum(d2, 0.0, out=d2)
    if X1 is X2:
        np.fill_diagonal(d2, 0.0)
    return d2


def _positive(value, field: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"{field} must be a positive number; got {value!r}") from None
    if not math.isfinite(number) or number <= 0.0:
        raise ValueError(f"{field} must be a positive finite number; got {value!r}")
    return number


class Kernel:
    """Base class: a positive semi-definite covariance function."""

    name = "kernel"

    def __call__(self, X1, X2=None) -> np.ndarray:
        """The covariance matrix ``k(X1, X2)``, shape ``(n, m)``; ``X2`` defaults to ``X1``."""
        A = as_points(X1, "X1")
        B = A if X2 is None else as_points(X2, "X2")
        if A.shape[1] != B.shape[1]:
            raise ValueError(
                f"X1 and X2 must have the same number of columns (input dimension); "
                f"got {A.shape[1]} and {B.shape[1]}"
            )
        return self._matrix(A, B)

    def diag(self, X) -> np.ndarray:
        """``k(x_i, x_i)`` for every row of ``X``, shape ``(n,)``, without the full matrix."""
        return self._diag(as_points(X, "X"))

    def _matrix(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def _diag(self, A: np.ndarray) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    @property
    def hyperparameters(self) -> dict:
        """The kernel's hyper-parameters by their thesis names."""
        return {}

    def __add__(self, other):
        return SumKernel(self, _as_kernel(other))

    __radd__ = __add__

    def __mul__(self, other):
        if isinstance(other, Kernel):
            return ProductKernel(self, other)
        return ScaledKernel(self, _positive(other, "kernel scale factor"))

    __rmul__ = __mul__

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.hyperparameters.items())
        return f"{type(self).__name__}({args})"


def _as_kernel(other) -> Kernel:
    if not isinstance(other, Kernel):
        raise TypeError(f"a kernel can only be added to another kernel; got {type(other).__name__}")
    return other


class StationaryKernel(Kernel):
    """A kernel ``sigma_f^2 * profile(d^2)`` of the Euclidean distance alone."""

    def __init__(self, sigma_f: float = 1.0, sigma_l: float = 1.0):
        self.sigma_f = _positive(sigma_f, "sigma_f")
        self.sigma_l = _positive(sigma_l, "sigma_l")

    @classmethod
    def from_original_code(cls, lenscale: float, kernel_sigma: float = 1.0, **extra):
        """Build from the authors' code's numbers: ``lenscale = sigma_l^2``, ``kernel_sigma = sigma_f^2``."""
        return cls(
            sigma_f=math.sqrt(_positive(kernel_sigma, "kernel_sigma")),
            sigma_l=math.sqrt(_positive(lenscale, "lenscale")),
            **extra,
        )

    @property
    def hyperparameters(self) -> dict:
        return {"sigma_f": self.sigma_f, "sigma_l": self.sigma_l}

    def profile(self, d2: np.ndarray, dim: int) -> np.ndarray:  # pragma: no cover
        """The unit-variance kernel as a function of squared distance ``d2``."""
        raise NotImplementedError

    def _matrix(self, A, B):
        return self.sigma_f**2 * self.profile(squared_distances(A, B), A.shape[1])

    def _diag(self, A):
        return np.full(A.shape[0], self.sigma_f**2 * float(self.profile(np.zeros(1), A.shape[1])[0]))


class SquaredExponential(StationaryKernel):
    """Squared exponential kernel, eq. 2.18a: ``sigma_f^2 exp(-d^2 / (2 sigma_l^2))``."""

    name = "se"

    def profile(self, d2, dim):
        return np.exp(-0.5 * d2 / self.sigma_l**2)


class Matern(StationaryKernel):
    """Matérn kernel, eq. 2.18b, for smoothness ``nu`` in {0.5, 1.5, 2.5}.

    With ``r = sqrt(2 nu) d / sigma_l`` the profile is ``exp(-r)``,
    ``(1 + r) exp(-r)`` or ``(1 + r + r^2/3) exp(-r)``. (The thesis' chapter 3
    calls the third one "Matérn 5/3"; it is the usual nu = 5/2.)
    """

    NUS = (0.5, 1.5, 2.5)

    def __init__(self, sigma_f: float = 1.0, sigma_l: float = 1.0, nu: float = 2.5):
        super().__init__(sigma_f, sigma_l)
        if nu not in self.NUS:
            raise ValueError(f"nu must be one of {', '.join(map(str, self.NUS))}; got {nu!r}")
        self.nu = float(nu)
        self.name = {0.5: "matern12", 1.5: "matern32", 2.5: "matern52"}[self.nu]

    @property
    def hyperparameters(self) -> dict:
        return {**super().hyperparameters, "nu": self.nu}

    def profile(self, d2, dim):
        r = np.sqrt(2.0 * self.nu * d2) / self.sigma_l
        if self.nu == 0.5:
            poly = 1.0
        elif self.nu == 1.5:
            poly = 1.0 + r
        else:
            poly = 1.0 + r + r**2 / 3.0
        return poly * np.exp(-r)


class RationalQuadratic(StationaryKernel):
    """Rational quadratic kernel, eq. 2.18c: ``sigma_f^2 (1 + d^2/(2 alpha sigma_l^2))^(-alpha)``.

    A scale mixture of squared exponentials with different lengthscales; it
    tends to the SE kernel as ``alpha -> inf``. ``alpha=None`` means the
    thesis' alpha = D/2 for D-dimensional inputs.
    """

    name = "rq"

    def __init__(self, sigma_f: float = 1.0, sigma_l: float = 1.0, alpha: float | None = None):
        super().__init__(sigma_f, sigma_l)
        self.alpha = None if alpha is None else _positive(alpha, "alpha")

    @property
    def hyperparameters(self) -> dict:
        return {**super().hyperparameters, "alpha": self.alpha}

    def alpha_for(self, dim: int) -> float:
        """The scale-mixture coefficient used for ``dim``-dimensional inputs."""
        return dim / 2.0 if self.alpha is None else self.alpha

    def profile(self, d2, dim):
        alpha = self.alpha_for(dim)
        return (1.0 + 0.5 * d2 / (alpha * self.sigma_l**2)) ** (-alpha)


class Periodic(StationaryKernel):
    """Periodic kernel, eq. 2.18d, repeating with period ``p`` in every input dimension.

    ``distance="per-dimension"`` (default) is MacKay's construction
    ``sigma_f^2 exp(-2 sum_i sin^2(pi |x_i - x'_i| / p) / sigma_l^2)``: a product
    of one-dimensional periodic kernels, positive semi-definite in any
    dimension, and gpytorch's ``PeriodicKernel``.

    ``distance="euclidean"`` is the thesis' literal form, ``sin^2(pi d / p)`` of
    the Euclidean distance ``d``. It equals the default in one dimension but is
    **not** positive semi-definite in two or more (its matrices can have
    negative eigenvalues); it is kept only to show that.
    """

    name = "periodic"
    DISTANCES = ("per-dimension", "euclidean")

    def __init__(self, sigma_f: float = 1.0, sigma_l: float = 1.0, period: float = 1.0,
                 distance: str = "per-dimension"):
        super().__init__(sigma_f, sigma_l)
        self.period = _positive(period, "period")
        if distance not in self.DISTANCES:
            raise ValueError(f"distance must be one of {', '.join(self.DISTANCES)}; got {distance!r}")
        self.distance = distance

    @property
    def hyperparameters(self) -> dict:
        return {**super().hyperparameters, "period": self.period, "distance": self.distance}

    def profile(self, d2, dim):
        s = np.sin(np.pi * np.sqrt(d2) / self.period)
        return np.exp(-2.0 * s**2 / self.sigma_l**2)

    def _matrix(self, A, B):
        if self.distance == "euclidean" or A.shape[1] == 1:
            return super()._matrix(A, B)
        s2 = np.zeros((A.shape[0], B.shape[0]))
        for j in range(A.shape[1]):  # D is small; avoids an (n, m, D) temporary
            s2 += np.sin(np.pi * (A[:, j, None] - B[None, :, j]) / self.period) ** 2
        return self.sigma_f**2 * np.exp(-2.0 * s2 / self.sigma_l**2)


class SumKernel(Kernel):
    """``k1 + k2``: the covariance of the sum of two independent processes."""

    name = "sum"

    def __init__(self, k1: Kernel, k2: Kernel):
        self.k1, self.k2 = k1, k2

    def _matrix(self, A, B):
        return self.k1._matrix(A, B) + self.k2._matrix(A, B)

    def _diag(self, A):
        return self.k1._diag(A) + self.k2._diag(A)

    def __repr__(self) -> str:
        return f"({self.k1!r} + {self.k2!r})"


class ProductKernel(Kernel):
    """``k1 * k2`` (element-wise): positive semi-definite by the Schur product theorem."""

    name = "product"

    def __init__(self, k1: Kernel, k2: Kernel):
        self.k1, self.k2 = k1, k2

    def _matrix(self, A, B):
        return self.k1._matrix(A, B) * self.k2._matrix(A, B)

    def _diag(self, A):
        return self.k1._diag(A) * self.k2._diag(A)

    def __repr__(self) -> str:
        return f"({self.k1!r} * {self.k2!r})"


class ScaledKernel(Kernel):
    """``c * k`` for a positive constant ``c``."""

    name = "scaled"

    def __init__(self, kernel: Kernel, factor: float):
        self.kernel, self.factor = kernel, factor

    def _matrix(self, A, B):
        return self.factor * self.kernel._matrix(A, B)

    def _diag(self, A):
        return self.factor * self.kernel._diag(A)

    def __repr__(self) -> str:
        return f"({self.factor!r} * {self.kernel!r})"


#: Short names -> (class, fixed arguments); the names ``make_kernel`` accepts.
KERNELS: dict[str, tuple[type, dict]] = {
    "se": (SquaredExponential, {}),
    "matern12": (Matern, {"nu": 0.5}),
    "matern32": (Matern, {"nu": 1.5}),
    "matern52": (Matern, {"nu": 2.5}),
    "rq": (RationalQuadratic, {}),
    "periodic": (Periodic, {}),
}


def make_kernel(name: str, **hyperparameters) -> Kernel:
    """A kernel by its short name, e.g. ``make_kernel("rq", sigma_l=0.1, alpha=1.0)``.

    Names: ``se``, ``matern12``, ``matern32``, ``matern52``, ``rq``, ``periodic``.

    Raises:
        ValueError: for an unknown name or a hyper-parameter the kernel does not take.
    """
    key = str(name).strip().lower()
    if key not in KERNELS:
        raise ValueError(f"kernel {name!r} does not exist; allowed kernels: {', '.join(KERNELS)}")
    cls, fixed = KERNELS[key]
    allowed = [p for p in inspect.signature(cls).parameters if p not in fixed]
    unknown = sorted(set(hyperparameters) - set(allowed))
    if unknown:
        raise ValueError(f"kernel {key!r} takes {', '.join(allowed)}; got unknown {', '.join(unknown)}")
    return cls(**fixed, **hyperparameters)
