"""Bench configuration: the schema (pydantic models) and the YAML loader.

>>> from ivdc_bench.config import load_config
>>> loaded = load_config("configs/fmvss126.yaml", overrides=["road.mu=0.5"])  # doctest: +SKIP
>>> loaded.config.road.mu  # doctest: +SKIP
0.5
"""

from ivdc_bench.config.loader import LoadedConfig, load_config
from ivdc_bench.config.schema import (
    AfsConfig,
    AfsSideSlipGains,
    AfsYawGains,
    BenchConfig,
    BrakeConfig,
    ControllerConfig,
    ControllerModelConfig,
    DlcConfig,
    DycConfig,
    DycSideSlipGains,
    Gains,
    OutputConfig,
    PowertrainConfig,
    ProceduresConfig,
    RhoConfig,
    RoadConfig,
    SimulationConfig,
    SisConfig,
    SwdConfig,
    TireConfig,
    VehicleConfig,
)

__all__ = [
    "load_config",
    "LoadedConfig",
    "BenchConfig",
    "VehicleConfig",
    "TireConfig",
    "BrakeConfig",
    "PowertrainConfig",
    "ControllerConfig",
    "ControllerModelConfig",
    "Gains",
    "AfsYawGains",
    "AfsSideSlipGains",
    "DycSideSlipGains",
    "AfsConfig",
    "DycConfig",
    "RhoConfig",
    "RoadConfig",
    "SimulationConfig",
    "ProceduresConfig",
    "SisConfig",
    "SwdConfig",
    "DlcConfig",
    "OutputConfig",
]
