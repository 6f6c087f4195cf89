"""Layer 6 of the data flow: the preparation region seen by three RGB-D cameras, segmented
into instances, each registered against the twin's meshes (which part it is, where it lies),
and cropped into part-centric three-view observations (paper section 3.1).

See ``docs/perception.md`` for the on-disk format the parser reads.
"""

from zap.perception.camera import VIEWS, Camera, CameraRig, RigConfig, default_rig
from zap.perception.capture import Capture, is_capture, load_real_capture
from zap.perception.depth_filter import DepthFilterConfig, filter_depth
from zap.perception.observations import FORMAT, ObservationSet, PartObservation, ViewCrop
from zap.perception.pipeline import OBSERVE_VERSION, ObserveConfig, observe, observe_capture
from zap.perception.register import RegisterConfig, Registration, register
from zap.perception.registration_file import (
    RegisteredInstance,
    RegistrationRecord,
    read_registration,
)
from zap.perception.render import DepthNoise, RenderConfig, SceneRenderer, part_colour
from zap.perception.segment import Segmentation, SegmentConfig, segment
from zap.perception.staging import StagedPart, StagedScene, StagingConfig, stage

__all__ = [
    "FORMAT",
    "OBSERVE_VERSION",
    "VIEWS",
    "Camera",
    "CameraRig",
    "Capture",
    "DepthFilterConfig",
    "DepthNoise",
    "ObservationSet",
    "ObserveConfig",
    "PartObservation",
    "RegisterConfig",
    "RegisteredInstance",
    "Registration",
    "RegistrationRecord",
    "RenderConfig",
    "RigConfig",
    "SceneRenderer",
    "SegmentConfig",
    "Segmentation",
    "StagedPart",
    "StagedScene",
    "StagingConfig",
    "ViewCrop",
    "default_rig",
    "filter_depth",
    "is_capture",
    "load_real_capture",
    "observe",
    "observe_capture",
    "part_colour",
    "read_registration",
    "register",
    "segment",
    "stage",
]
