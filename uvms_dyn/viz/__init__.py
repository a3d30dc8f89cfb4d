"""The arm in the browser: meshcat scene, live view, recorded playback, standalone pages.

meshcat is imported only when something is drawn (a missing meshcat raises
:class:`~uvms_dyn.errors.ViewerError` with an install hint), so importing this
package, like ``import uvms_dyn``, works without it.

* :class:`ArmScene` (:mod:`.scene`): the arm, its ghost at the desired
  configuration, AUV (or the vehicle the arm rides, from its geometry), pool, current
  and force arrows, claw-tip trail (and the vehicle origin's).
* :class:`StationScene` (:mod:`.station`): the scene of a vehicle in dynamic positioning,
  with its thrusters' arrows and its set-point's ghost.
* :class:`MeshcatServer` (:mod:`.server`): a server on 127.0.0.1 that stops for sure.
* :class:`LiveView` (:mod:`.live`): the simulator's observer.
* :func:`make_playback`, :func:`playback_from_record`, :func:`load_playback`,
  :func:`record_playback`, :func:`playback_html`, :func:`write_run_html`,
  :func:`playback_page` (:mod:`.playback`).
* ``uvms view`` (:mod:`.command`).
"""

from uvms_dyn.viz.live import LiveView
from uvms_dyn.viz.playback import (
    Playback,
    load_playback,
    make_playback,
    playback_from_record,
    playback_html,
    playback_page,
    record_playback,
    write_html,
    write_run_html,
)
from uvms_dyn.viz.scene import ArmScene, send_poses
from uvms_dyn.viz.server import MeshcatServer
from uvms_dyn.viz.station import StationScene

__all__ = [
    "ArmScene",
    "LiveView",
    "MeshcatServer",
    "Playback",
    "StationScene",
    "load_playback",
    "make_playback",
    "playback_from_record",
    "playback_html",
    "playback_page",
    "record_playback",
    "send_poses",
    "write_html",
    "write_run_html",
]
