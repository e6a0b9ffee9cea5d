"""The bridge core: plant state -> periodic J1939 frames, ECU frames -> actuator command.

No ROS in here: the ROS node (``can_bridge_node``) feeds :meth:`J1939Bridge.update_plant`,
:meth:`update_operator` and, in mirror mode, :meth:`update_command`, and receives commands through
the ``on_command`` callback. Frames go out through ``send`` (normally a
:class:`~.bus.ResilientBus`), frames come in through :meth:`handle_frame`, and :meth:`poll` must
be called often (every few ms) to run the transmit schedule, the address claim timers and the
command timeouts. All public methods are thread-safe.

Emulated controller applications (CAs), each with its own address claim:

* ``engine`` (default SA 0x00): EEC1, EEC2, LFE1, CCVS1
* ``transmission`` (default SA 0x03): ETC1, ETC2, HSTS1, HSTS2
* ``cab`` (default SA 0x05, disabled with address -1): OPI1, once an operator input is known
* ``ecu`` (mirror mode only, default SA 0x27): TSC1, HCMD1, TC1, HCMD2 from the controller node

ECU mode, safety rules: a received request outside its range saturates (HCMD1 currents to the
DBC maximum, TSC1 speed to [idle_speed, max_speed]) and is counted, it never rejects a command;
an HCMD2 whose brake torque cannot be read is rejected and the previous HCMD2 request holds
until its timeout; every safe command (HCMD1 timed out or never received) has 0 mA and the
spring-applied park brake applied, which is released only while HCMD1 and HCMD2 are current;
the service brakes keep the last accepted HCMD2 request after its timeout (never dropped to 0).
"""

from __future__ import annotations

import collections
import enum
import logging
import threading
from collections.abc import Callable
from dataclasses import dataclass, field

import can

from mwm_common.faults import SensorFaults, tick_of
from mwm_plant.machine import default_facts

from . import mapping
from .address_claim import AddressClaimer, ClaimAction, ClaimState, Name
from .busload import BusLoadMeter
from .canfaults import CanFaults
from .codec import DecodedMessage, J1939Codec, Value
from .dispatcher import RxDispatcher, valid_id
from .dm import DiagnosticService
from .ids import GLOBAL_ADDRESS, PGN_ADDRESS_CLAIMED, PGN_REQUEST
from .mapping import Command, OperatorState, PlantState
from .scheduler import TxScheduler

LOG = logging.getLogger(__name__)

ENGINE, TRANSMISSION, CAB, ECU = "engine", "transmission", "cab", "ecu"

NODE_MESSAGES: dict[str, tuple[str, ...]] = {
    ENGINE: ("EEC1", "EEC2", "LFE1", "CCVS1"),
    TRANSMISSION: ("ETC1", "ETC2", "HSTS1", "HSTS2"),
    CAB: ("OPI1",),
    ECU: ("TSC1", "HCMD1", "TC1", "HCMD2"),
}
COMMAND_MESSAGES = NODE_MESSAGES[ECU]
_CLAIM_PF = {PGN_ADDRESS_CLAIMED >> 8, PGN_REQUEST >> 8}

DEFAULT_NAMES: dict[str, Name] = {
    # industry group 0 (global), function 0 engine / 3 transmission / 5 shift console,
    # identity numbers of the emulator; not arbitrary address capable.
    ENGINE: Name(identity_number=0x1A001, manufacturer_code=0, function=0),
    TRANSMISSION: Name(identity_number=0x1A003, manufacturer_code=0, function=3),
    CAB: Name(identity_number=0x1A005, manufacturer_code=0, function=5),
    ECU: Name(identity_number=0x1A027, manufacturer_code=0, function=130, vehicle_system=0),
}


class Mode(enum.Enum):
    ECU = "ecu"  # an ECU on the bus commands the plant: publish actuator_command
    MIRROR = "mirror"  # controller_node commands the plant: put its commands on the bus


# s after each point of the 10 ms tick grid at which the periodic frames start (the plant
# publishes its state at the grid points: see scheduler.py)
TX_GRID_PHASE_S = 0.002


def default_tx_periods() -> dict[str, float]:
    return {
        "EEC1": 0.010,
        "EEC2": 0.050,
        "LFE1": 0.100,
        "CCVS1": 0.100,
        "ETC1": 0.010,
        "ETC2": 0.100,
        "HSTS1": 0.020,
        "HSTS2": 0.020,
        "OPI1": 0.020,
        "TC1": 0.050,
        "HCMD2": 0.020,
    }


def default_rx_periods() -> dict[str, float]:
    return {"TSC1": 0.010, "HCMD1": 0.010, "TC1": 0.050, "HCMD2": 0.020}


@dataclass
class BridgeConfig:
    mode: Mode = Mode.ECU
    engine_address: int = 0x00
    transmission_address: int = 0x03
    cab_address: int = 0x05  # -1: do not emulate the cab controls (no OPI1)
    ecu_address: int = 0x27  # expected command source; -1 = accept any source (ECU mode)
    names: dict[str, Name] = field(default_factory=lambda: dict(DEFAULT_NAMES))
    # N m, EEC1 percent torque base (J1939 SPN 544): the plant's peak torque
    reference_torque: float = field(default_factory=lambda: default_facts().reference_torque_nm)
    command_timeout_periods: float = 3.0
    tx_periods: dict[str, float] = field(default_factory=default_tx_periods)
    rx_periods: dict[str, float] = field(default_factory=default_rx_periods)
    # rad/s, engine speed request without TSC1 and without pedal: the plant's idle speed
    idle_speed: float = field(default_factory=lambda: default_facts().idle_speed_rad_s)
    # rad/s, request at full accelerator pedal without TSC1: the plant's maximum speed
    max_speed: float = field(default_factory=lambda: default_facts().max_speed_rad_s)
    state_timeout: float = 0.5  # s without machine_state -> transmit "not available"
    operator_timeout: float = 1.0  # s without operator_input -> pedal "not available"
    bitrate: int = 250000
    recent_window: float = 1.0  # s: diagnostics WARN about saturated/rejected/dropped input

    def timeout(self, message: str) -> float:
        return self.command_timeout_periods * self.rx_periods[message]


@dataclass
class DiagItem:
    """One diagnostic status (level 0 OK, 1 WARN, 2 ERROR, 3 STALE)."""

    name: str
    level: int
    message: str
    values: dict[str, str]


@dataclass
class _RxCmd:
    last: float | None = None
    source: int | None = None
    timed_out: bool = True
    timeouts: int = 0


class J1939Bridge:
    def __init__(
        self,
        codec: J1939Codec,
        config: BridgeConfig,
        send: Callable[[can.Message], bool],
        on_command: Callable[[Command], None] | None = None,
        rng: Callable[[], float] | None = None,
    ) -> None:
        self.codec = codec
        self.cfg = config
        self._send_fn = send
        self.on_command = on_command
        self._lock = threading.RLock()
        self.claimers: dict[str, AddressClaimer] = {}
        addresses = {ENGINE: config.engine_address, TRANSMISSION: config.transmission_address}
        if config.cab_address >= 0:
            addresses[CAB] = config.cab_address
        if config.mode is Mode.MIRROR:
            if config.ecu_address < 0:
                raise ValueError("mirror mode needs an ecu_address to transmit from")
            addresses[ECU] = config.ecu_address
        for node, addr in addresses.items():
            claimer = AddressClaimer(config.names[node], addr, node)
            if rng is not None:
                claimer.rng = rng
            self.claimers[node] = claimer
        self._pending_claims: list[ClaimAction] = []
        self.scheduler = TxScheduler(grid_phase=TX_GRID_PHASE_S)
        for node in self.claimers:
            for name in NODE_MESSAGES[node]:
                if node == ECU and name in ("TSC1", "HCMD1"):
                    continue  # sent on every actuator_command (event driven)
                self.scheduler.add(name, node, config.tx_periods[name])
        self.tx: collections.Counter[str] = collections.Counter()
        self.tx_failed: collections.Counter[str] = collections.Counter()
        self.tx_suppressed: collections.Counter[str] = collections.Counter()
        self.clamped: collections.Counter[str] = collections.Counter()
        self.events: collections.Counter[str] = collections.Counter()
        self.load = BusLoadMeter(config.bitrate)
        self.dispatcher = RxDispatcher(codec)
        self._register_routes()
        self._command_pgns = {codec.message(m).pgn for m in COMMAND_MESSAGES}
        # inputs
        self.plant: PlantState | None = None
        self.plant_time: float | None = None
        self.operator: OperatorState | None = None
        self.operator_time: float | None = None
        self.mirror_cmd: Command | None = None
        self.mirror_time: float | None = None
        # ECU commands (ECU mode)
        self.rxcmd: dict[str, _RxCmd] = {m: _RxCmd() for m in COMMAND_MESSAGES}
        self.currents = (0.0, 0.0, 0.0)
        self.tsc1_speed: float | None = None
        self.gear_request = 0
        self.brakes = (0.0, 0.0)
        self.diff_lock = False
        self.park_brake_release = False
        self.rx_clamped_last: float | None = None  # last received value saturated
        self.rx_rejected_last: float | None = None  # last command frame rejected
        self._last_safe_publish = -1e9
        self.commands_published = 0
        self.started = False
        self._outputs: list[Command] = []
        # diagnostics hook: DTC monitor, DM1/DM2/DM11 and the transport protocol (dm.py)
        self.dm = DiagnosticService(self, config.mode is Mode.MIRROR)
        self._init_faults()

    def _init_faults(self) -> None:
        """CAN faults (j1939.canfaults) and the sensor faults as the ECU sees them."""
        self.canfaults = CanFaults(self.codec)
        self.sensor_faults = SensorFaults()

    # -- set-up ------------------------------------------------------------------------
    def _register_routes(self) -> None:
        d = self.dispatcher
        d.register("AC", self._on_address_claimed)
        d.register("RQST", self._on_request, destinations=self._is_global_or_ours)
        if self.cfg.mode is Mode.ECU:
            src = None if self.cfg.ecu_address < 0 else self._is_ecu
            d.register("TSC1", self._on_tsc1, src, self._is_node_address(ENGINE))
            d.register("HCMD1", self._on_hcmd1, src, self._is_node_address(TRANSMISSION))
            d.register("TC1", self._on_tc1, src, self._is_node_address(TRANSMISSION))
            d.register("HCMD2", self._on_hcmd2, src)

    def _is_ecu(self, source: int) -> bool:
        return source == self.cfg.ecu_address

    def _is_node_address(self, node: str) -> Callable[[int | None], bool]:
        def check(dest: int | None) -> bool:
            c = self.claimers[node]
            return dest is not None and c.owns(dest)

        return check

    def _is_global_or_ours(self, dest: int | None) -> bool:
        if dest is None or dest == GLOBAL_ADDRESS:
            return True
        return any(c.owns(dest) for c in self.claimers.values())

    def is_urgent(self, frame: can.Message) -> bool:
        """Cheap test (no decoding, no lock) used by the receive queue when it is behind: a
        command message from the ECU (ECU mode), an Address Claimed or a Request."""
        fid = frame.arbitration_id
        if not frame.is_extended_id or not 0 <= fid <= 0x1FFFFFFF:
            return False
        pf = (fid >> 16) & 0xFF
        if pf in _CLAIM_PF:
            return True
        if self.cfg.mode is not Mode.ECU:
            return False
        if self.cfg.ecu_address >= 0 and fid & 0xFF != self.cfg.ecu_address:
            return False
        return ((fid >> 8) & (0x3FF00 if pf < 240 else 0x3FFFF)) in self._command_pgns

    def start(self, now: float) -> None:
        """Claim all addresses and start the schedule (call again after a bus reconnect)."""
        with self._lock:
            for c in self.claimers.values():
                self._queue_claims(c.start(now))
            self.scheduler.start(now + 0.25)
            self.started = True
            self._flush_claims(now)

    # -- inputs ------------------------------------------------------------------------
    def update_plant(self, state: PlantState, now: float) -> None:
        with self._lock:
            self.plant, self.plant_time = state, now
            self.dm.update_plant(state, now)  # diagnostics hook
            self.canfaults.update(state.active_faults, now)

    def update_operator(self, op: OperatorState, now: float) -> None:
        with self._lock:
            self.operator, self.operator_time = op, now

    def update_command(self, cmd: Command, now: float) -> None:
        """Mirror mode: controller_node's command; TSC1 and HCMD1 go out at once."""
        if self.cfg.mode is not Mode.MIRROR:
            return
        with self._lock:
            self.mirror_cmd, self.mirror_time = cmd, now
            sig = mapping.command_signals(cmd)
            for name in ("TSC1", "HCMD1"):
                self._transmit(name, ECU, sig[name], now)

    # -- receive -----------------------------------------------------------------------
    def handle_frame(self, frame: can.Message, now: float) -> None:
        """A received frame, through the CAN faults (lost, delayed, corrupted, bus-off)."""
        received = self.canfaults.receive(frame, now)
        if received is not None:
            self._handle_frame(received, now)

    def _handle_frame(self, frame: can.Message, now: float) -> None:
        outputs: list[Command] = []
        with self._lock:
            self._outputs = outputs
            self.load.add(now, len(frame.data), frame.is_extended_id)
            if frame.is_extended_id and not frame.is_error_frame and valid_id(frame):
                sa = frame.arbitration_id & 0xFF
                pgn_pf = (frame.arbitration_id >> 16) & 0xFF
                if pgn_pf != (PGN_ADDRESS_CLAIMED >> 8) and any(
                    c.owns(sa) for c in self.claimers.values()
                ):
                    self.events["address_conflict"] += 1
            if not self.dm.handle_frame(frame, now):  # diagnostics hook: TP.CM / TP.DT
                self.dispatcher.dispatch(frame, now)
            self._flush_claims(now)
            self._outputs = []
        for cmd in outputs:
            self._publish(cmd)

    def _on_address_claimed(self, msg: DecodedMessage, now: float) -> None:
        name = Name.from_signals(msg.values).value
        for c in self.claimers.values():
            before = c.state
            self._queue_claims(c.on_address_claimed(msg.source, name, now))
            if c.state is not before:
                LOG.warning(
                    "address claim %s: %s -> %s (address %d)",
                    c.label,
                    before.value,
                    c.state.value,
                    c.address,
                )

    def _on_request(self, msg: DecodedMessage, now: float) -> None:
        pgn = int(msg.raw["RequestedPGN"])
        dest = GLOBAL_ADDRESS if msg.destination is None else msg.destination
        self.events["requests"] += 1
        if self.dm.on_request(pgn, msg.source, dest, now):  # diagnostics hook: DM1/DM2/DM11
            return
        for node, c in self.claimers.items():
            if dest != GLOBAL_ADDRESS and not c.owns(dest):
                continue
            if pgn == PGN_ADDRESS_CLAIMED:
                self._queue_claims(c.on_request(dest, now))
                continue
            names = [n for n in NODE_MESSAGES[node] if self.codec.message(n).pgn == pgn]
            if names and (node != CAB or self.operator is not None):
                values = self._values_for(names[0], now)
                if self._transmit(names[0], node, values, now):
                    self.events["requests_answered"] += 1
            elif dest != GLOBAL_ADDRESS and c.can_transmit(now):
                self.events["requests_nacked"] += 1
                self._transmit(
                    "ACKM",
                    node,
                    {
                        "AckControl": 1,
                        "AckGroupFunction": 0xFF,
                        "AckAddress": msg.source,
                        "AckPGN": pgn,
                    },
                    now,
                )

    def _fresh(self, name: str, now: float) -> bool:
        r = self.rxcmd[name]
        return r.last is not None and now - r.last <= self.cfg.timeout(name)

    def _mark_rx(self, name: str, msg: DecodedMessage, now: float) -> None:
        r = self.rxcmd[name]
        r.last, r.source = now, msg.source
        if r.timed_out:
            r.timed_out = False
            LOG.info("%s from 0x%02X: command stream (re)started", name, msg.source)

    def _count_clamped(
        self, message: str, signals: tuple[str, ...] | list[str], now: float
    ) -> None:
        for sig in signals:
            self.clamped[f"{message}.{sig}"] += 1
            self.rx_clamped_last = now

    def _on_hcmd1(self, msg: DecodedMessage, now: float) -> None:
        res = mapping.currents_from_signals(msg)
        if res.reject is not None:
            # the previous command holds until the HCMD1 timeout, then the safe state
            self.events[f"HCMD1_rejected_{res.reject}"] += 1
            self.rx_rejected_last = now
            return
        self._count_clamped("HCMD1", res.clamped, now)
        if res.substituted:
            self.events["HCMD1_na_channels"] += res.substituted
        self.currents = (res.pump_current_a, res.pump_current_b, res.motor_current)
        self._mark_rx("HCMD1", msg, now)
        self._outputs.append(self._command(now))

    def _on_tsc1(self, msg: DecodedMessage, now: float) -> None:
        speed, problem, clamped = mapping.speed_request_from_tsc1(
            msg, self.cfg.idle_speed, self.cfg.max_speed
        )
        if problem is not None:
            self.events[f"TSC1_{problem}"] += 1
        if clamped:
            self._count_clamped("TSC1", ("EngRqedSpeed_SpeedLimit",), now)
        self.tsc1_speed = speed
        self._mark_rx("TSC1", msg, now)

    def _on_tc1(self, msg: DecodedMessage, now: float) -> None:
        gear, problem = mapping.gear_from_tc1(msg)
        if problem is not None:
            self.events[f"TC1_{problem}"] += 1
        self.gear_request = gear
        self._mark_rx("TC1", msg, now)

    def _on_hcmd2(self, msg: DecodedMessage, now: float) -> None:
        res = mapping.brakes_from_hcmd2(msg, self.diff_lock)
        if res.reject is not None:
            # the previous brake request (and park brake) holds until the HCMD2 timeout
            self.events[f"HCMD2_rejected_{res.reject}"] += 1
            self.rx_rejected_last = now
            return
        self.brakes = (res.front, res.rear)
        self.diff_lock = res.diff_lock
        self.park_brake_release = res.park_brake_release
        self._mark_rx("HCMD2", msg, now)

    # -- command assembly (ECU mode) ---------------------------------------------------
    def operator_speed_demand(self, now: float) -> float:
        """Engine speed without TSC1 override: idle + pedal * (max - idle), idle if no pedal."""
        op = self.operator
        if (
            op is None
            or self.operator_time is None
            or now - self.operator_time > self.cfg.operator_timeout
        ):
            return self.cfg.idle_speed
        pedal = min(max(op.accelerator_pedal, 0.0), 1.0)
        return self.cfg.idle_speed + pedal * (self.cfg.max_speed - self.cfg.idle_speed)

    def _command(self, now: float) -> Command:
        currents = self.currents if self._fresh("HCMD1", now) else (0.0, 0.0, 0.0)
        if self._fresh("TSC1", now) and self.tsc1_speed is not None:
            speed = self.tsc1_speed
        else:
            speed = self.operator_speed_demand(now)
        hcmd2 = self._fresh("HCMD2", now)
        return Command(
            pump_current_a=currents[0],
            pump_current_b=currents[1],
            motor_current=currents[2],
            engine_speed_request=speed,
            gear_request=self.gear_request if self._fresh("TC1", now) else 0,
            # service brakes: the last accepted request, also after the HCMD2 timeout (never
            # dropped to 0 N m while the park brake is still engaging; the plant's watchdog
            # keeps them the same way); 0 N m before the first HCMD2
            brake_torque_front=self.brakes[0],
            brake_torque_rear=self.brakes[1],
            diff_lock=self.diff_lock if hcmd2 else False,
            # spring-applied park brake: released only while HCMD1 and HCMD2 are current
            park_brake_release=hcmd2 and self.park_brake_release and self._fresh("HCMD1", now),
        )

    def _publish(self, cmd: Command) -> None:
        self.commands_published += 1
        if self.on_command is not None:
            self.on_command(cmd)

    # -- transmit ----------------------------------------------------------------------
    def _queue_claims(self, actions: list[ClaimAction]) -> None:
        self._pending_claims.extend(actions)

    def _flush_claims(self, now: float) -> None:
        keep = []
        for a in self._pending_claims:
            if a.at > now:
                keep.append(a)
                continue
            fid, data = self.codec.encode(
                "AC", a.name.to_signals(), source=a.source, destination=GLOBAL_ADDRESS
            )
            self._send_frame("AC", fid, data, now)
        self._pending_claims = keep

    def _send_frame(self, name: str, fid: int, data: bytes, now: float) -> bool:
        msg = can.Message(arbitration_id=fid, data=data, is_extended_id=True)
        ok = self.canfaults.send(msg, now, self._send_fn)
        if ok:
            self.tx[name] += 1
            self.load.add(now, len(data))
        else:
            self.tx_failed[name] += 1
        return ok

    def _transmit(self, name: str, node: str, values: dict[str, Value], now: float) -> bool:
        c = self.claimers[node]
        if not c.can_transmit(now):
            self.tx_suppressed[name] += 1
            return False
        clamped: list[str] = []
        fid, data = self.codec.encode(name, values, source=c.address, clamped=clamped)
        for sig in clamped:
            self.clamped[f"{name}.{sig}"] += 1
        return self._send_frame(name, fid, data, now)

    def _plant_ctx(self, now: float) -> mapping.EngineContext:
        ctx = mapping.EngineContext(
            self.cfg.reference_torque,
            self.claimers[ENGINE].address,
            self.claimers[TRANSMISSION].address,
        )
        if self.cfg.mode is Mode.MIRROR:
            if self.mirror_time is not None and now - self.mirror_time <= self._mirror_timeout():
                ctx.speed_controller = ctx.gear_controller = self.claimers[ECU].address
        else:
            if self._fresh("TSC1", now) and self.tsc1_speed is not None:
                ctx.speed_controller = self.rxcmd["TSC1"].source
            if self._fresh("TC1", now) and self.gear_request:
                ctx.gear_controller = self.rxcmd["TC1"].source
        return ctx

    def _mirror_timeout(self) -> float:
        return self.cfg.timeout("HCMD1")

    def _values_for(self, name: str, now: float) -> dict[str, Value]:
        if name in COMMAND_MESSAGES:
            cmd = self.mirror_cmd or Command()
            return mapping.command_signals(cmd)[name]
        if name == "OPI1":
            return mapping.operator_signals(self.operator or OperatorState())
        plant = self.plant
        if self.plant_time is None or now - self.plant_time > self.cfg.state_timeout:
            plant = None
        op = self.operator
        if self.operator_time is None or now - self.operator_time > self.cfg.operator_timeout:
            op = None
        return mapping.plant_signals(plant, op, self._plant_ctx(now), self._sensors(plant))[name]

    def _sensors(self, plant: PlantState | None) -> mapping.SensorReadings | None:
        """What the sensors read under the plant's active sensor faults (None: no fault);
        the tick of SensorFaults is the state's index at 100 Hz, round(sim_time * 100)."""
        if plant is None or not plant.active_faults:
            return None
        state = {f: getattr(plant, f) for f in mapping.SENSOR_SIGNALS}
        return self.sensor_faults.apply(plant.active_faults, state, tick_of(plant.sim_time))

    def _poll_faults(self, now: float) -> None:
        """Delayed frames due now; the rejoin (address claim again) after a bus-off."""
        tx, rx = self.canfaults.due(now)
        for frame in tx:
            self._send_fn(frame)
        for frame in rx:
            self._handle_frame(frame, now)
        if self.canfaults.rejoined:
            self.canfaults.rejoined = False
            self.events["bus_off_rejoins"] += 1
            LOG.warning("bus-off ended: claiming the addresses again")
            self.start(now)

    def poll(self, now: float) -> float:
        """Run timers: pending claims, due periodic messages, command timeouts. Returns the
        time of the next thing to do (a caller may sleep until then; new frames or inputs never
        need an earlier poll)."""
        outputs: list[Command] = []
        self._poll_faults(now)
        with self._lock:
            if not self.started:
                return now + 0.010
            self._flush_claims(now)
            for entry in self.scheduler.due(now):
                name = entry.key
                if name == "OPI1" and self.operator is None:
                    continue
                if entry.node == ECU:
                    if self.mirror_time is None or now - self.mirror_time > self._mirror_timeout():
                        continue  # controller silent: the mirrored ECU is silent too
                self._transmit(name, entry.node, self._values_for(name, now), now)
            self.dm.poll(now)  # diagnostics hook: DM1 schedule, TP sessions
            if self.cfg.mode is Mode.ECU:
                for name, r in self.rxcmd.items():
                    if not r.timed_out and not self._fresh(name, now):
                        r.timed_out = True
                        r.timeouts += 1
                        LOG.warning(
                            "%s command timeout (%.0f ms without a valid frame)",
                            name,
                            1000 * self.cfg.timeout(name),
                        )
                if (
                    self.rxcmd["HCMD1"].timed_out
                    and now - self._last_safe_publish >= self.cfg.rx_periods["HCMD1"]
                ):
                    self._last_safe_publish = now
                    outputs.append(self._command(now))
            wake = self._next_wake(now)
        for cmd in outputs:
            self._publish(cmd)
        return wake

    def _next_wake(self, now: float) -> float:
        times = [now + 0.010]
        nd = self.scheduler.next_due()
        if nd is not None:
            times.append(nd)
        times.extend(a.at for a in self._pending_claims)
        dm_wake = self.dm.next_wake()  # diagnostics hook
        if dm_wake is not None:
            times.append(dm_wake)
        held = self.canfaults.next_due()
        if held is not None:
            times.append(held)
        for c in self.claimers.values():
            if c.state is ClaimState.CLAIMING:
                times.append(c.claim_time + 0.25)
        if self.cfg.mode is Mode.ECU:
            for name, r in self.rxcmd.items():
                if not r.timed_out and r.last is not None:
                    times.append(r.last + self.cfg.timeout(name) + 1e-4)
            if self.rxcmd["HCMD1"].timed_out:
                times.append(self._last_safe_publish + self.cfg.rx_periods["HCMD1"])
        return min(times)

    # -- diagnostics -------------------------------------------------------------------
    def claim_states(self) -> dict[str, ClaimState]:
        with self._lock:
            return {n: c.state for n, c in self.claimers.items()}

    def diagnostics(
        self,
        now: float,
        bus_counters: dict[str, int] | None = None,
        bus_up: bool = True,
        bus_info: str = "",
        bus_status: tuple[int, str, dict[str, str]] | None = None,
    ) -> list[DiagItem]:
        """The bridge's diagnostic items; ``bus_status`` (``ResilientBus.status``: level,
        message, values) gives the ``can bus`` item, else ``bus_counters`` / ``bus_up``."""
        with self._lock:
            items: list[DiagItem] = []
            bus_vals = {k: str(v) for k, v in (bus_counters or {}).items()}
            bus_level, bus_text = (0, "up") if bus_up else (2, "bus lost, reconnecting")
            if bus_status is not None:
                bus_level, bus_text, status_vals = bus_status
                bus_vals.update(status_vals)
            load = self.load.load(now)
            bus_vals["bus_load_percent"] = f"{100 * load:.1f}"
            bus_vals["bitrate"] = str(self.cfg.bitrate)
            bus_vals["channel_info"] = bus_info
            items.append(
                DiagItem(
                    "can bus",
                    bus_level,
                    bus_text,
                    bus_vals,
                )
            )
            vals: dict[str, str] = {}
            level = 0
            for node, c in self.claimers.items():
                c.can_transmit(now)  # advances CLAIMING -> CLAIMED after 250 ms
                for k, v in c.summary().items():
                    vals[f"{node}.{k}"] = str(v)
                if c.state is ClaimState.CANNOT_CLAIM:
                    level = 2
                elif c.state is not ClaimState.CLAIMED and level < 1:
                    level = 1
            vals["address_conflict_frames"] = str(self.events["address_conflict"])
            items.append(
                DiagItem(
                    "address claim",
                    level,
                    "all addresses claimed"
                    if level == 0
                    else ("cannot claim an address" if level == 2 else "claiming"),
                    vals,
                )
            )
            if self.cfg.mode is Mode.ECU:
                vals = {}
                lvl = 0
                msgs = []
                for name, r in self.rxcmd.items():
                    fresh = self._fresh(name, now)
                    vals[f"{name}.state"] = (
                        "ok" if fresh else ("never received" if r.last is None else "timed out")
                    )
                    vals[f"{name}.timeouts"] = str(r.timeouts)
                    vals[f"{name}.timeout_ms"] = f"{1000 * self.cfg.timeout(name):.0f}"
                    vals[f"{name}.source"] = "-" if r.source is None else f"0x{r.source:02X}"
                    if not fresh and r.last is not None:
                        msgs.append(name)
                if not self._fresh("HCMD1", now):
                    lvl = 2 if self.rxcmd["HCMD1"].last is not None else 1
                elif msgs:
                    lvl = 1
                vals["commands_published"] = str(self.commands_published)
                cmd = self._command(now)
                vals["park_brake"] = "released" if cmd.park_brake_release else "applied"
                if self.rxcmd["HCMD1"].last is None:
                    text = "no HCMD1 received yet: safe state (0 mA, park brake applied)"
                elif msgs:
                    text = "timeout: " + ", ".join(msgs)
                    if "HCMD1" in msgs:
                        text += "; safe state (0 mA, park brake applied)"
                    elif "HCMD2" in msgs:
                        text += "; park brake applied"
                else:
                    text = "commands current"
                recent = self.cfg.recent_window
                if self.rx_clamped_last is not None and now - self.rx_clamped_last <= recent:
                    text += "; requests saturated to their range (see clamped.*)"
                    lvl = max(lvl, 1)
                if self.rx_rejected_last is not None and now - self.rx_rejected_last <= recent:
                    text += "; command frames rejected (see event.*_rejected_*)"
                    lvl = max(lvl, 1)
                items.append(DiagItem("command timeout", lvl, text, vals))
            vals = {f"rx.{k}": str(v) for k, v in sorted(self.dispatcher.rx.items())}
            vals.update({f"tx.{k}": str(v) for k, v in sorted(self.tx.items())})
            vals.update({f"tx_failed.{k}": str(v) for k, v in sorted(self.tx_failed.items())})
            vals.update(
                {f"tx_suppressed.{k}": str(v) for k, v in sorted(self.tx_suppressed.items())}
            )
            items.append(
                DiagItem(
                    "messages",
                    0,
                    f"{sum(self.tx.values())} sent, {sum(self.dispatcher.rx.values())} received",
                    vals,
                )
            )
            errs = {f"rx_error.{k}": str(v) for k, v in sorted(self.dispatcher.errors.items())}
            errs.update({f"event.{k}": str(v) for k, v in sorted(self.events.items())})
            errs.update({f"clamped.{k}": str(v) for k, v in sorted(self.clamped.items())})
            errs["last_error"] = self.dispatcher.last_error
            n_err = sum(self.dispatcher.errors.values())
            items.append(DiagItem("rx errors", 1 if n_err else 0, f"{n_err} frames ignored", errs))
            state_ok = (
                self.plant_time is not None and now - self.plant_time <= self.cfg.state_timeout
            )
            items.append(
                DiagItem(
                    "machine state",
                    0 if state_ok else 1,
                    "current" if state_ok else "no machine_state: sending not available",
                    {},
                )
            )
            return items
