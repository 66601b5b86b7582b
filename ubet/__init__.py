"""ubet: Unsteady Blade Element Theory for flapping wings (Truong et al.)."""

from .coefficients import Coefficients
from .errors import (
    CaseFileError,
    CoefficientError,
    ConditionsError,
    GeometryError,
    KinematicsError,
    OutputExistsError,
    UBETError,
)
from .geometry import WingGeometry
from .kinematics import FourierSeries, Kinematics, PeriodicTable
from .simulate import Case, Conditions, Discretisation, simulate

__version__ = "0.1.0"

__all__ = [
    "Case",
    "Coefficients",
    "Conditions",
    "Discretisation",
    "FourierSeries",
    "Kinematics",
    "PeriodicTable",
    "WingGeometry",
    "simulate",
    "UBETError",
    "KinematicsError",
    "GeometryError",
    "ConditionsError",
    "CoefficientError",
    "CaseFileError",
    "OutputExistsError",
    "__version__",
]
