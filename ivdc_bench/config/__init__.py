"""Bench configuration: the schema (pydantic models) and the YAML loader.

>>> from ivdc_bench.config import load_config
>>> loaded = load_config("configs/fmvss126.yaml", overrides=["road.mu=0.5"])  # doctest: +SKIP
>>> loaded.config.road.mu  # doctest: +SKIP
0.5
"""

from ivdc_bench.config.loader import LoadedConfig, load_config, load_part, part_kind
from ivdc_bench.config.schema import BenchConfig, OutputConfig, RoadConfig, SimulationConfig
from ivdc_bench.config.schema_controller import (
    AfsConfig,
    AfsSideSlipGains,
    AfsYawGains,
    ControllerConfig,
    ControllerModelConfig,
    DycConfig,
    DycSideSlipGains,
    Gains,
    RhoConfig,
)
from ivdc_bench.config.schema_procedures import DlcConfig, ProceduresConfig, SisConfig, SwdConfig
from ivdc_bench.config.schema_vehicle import BrakeConfig, PowertrainConfig, TireConfig, VehicleConfig

__all__ = [
    "load_config",
    "load_part",
    "part_kind",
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
