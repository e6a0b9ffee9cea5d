"""SAE J1939-81 NAME and address claim state machine (one instance per emulated ECU).

The state machine is pure: it is fed events with the current time and returns
:class:`ClaimAction` items (frames to send now or later); the caller owns the bus.

Rules implemented (J1939-81):

* On start the CA sends Address Claimed (PGN 60928, to global, data = NAME) from its
  preferred address and waits 250 ms before any other traffic (state CLAIMING, then CLAIMED).
* A Request (PGN 59904) for Address Claimed, to global or to the CA's address, is answered
  with Address Claimed, or with Cannot Claim (Address Claimed from the null address 254, after
  a pseudo-random delay of 0..153 ms) once the CA has lost its address.
* An Address Claimed from another CA for *our* address: the numerically lower NAME wins. If ours
  is lower we defend by sending our Address Claimed again. If ours is higher we lose: an
  arbitrary-address-capable CA claims the next free address of 128..247 (the dynamic range)
  and starts again; otherwise it sends Cannot Claim (after 0..153 ms) and goes silent
  (state CANNOT_CLAIM).
* Claims of other addresses are recorded (address table) so a new address is picked free.
"""

from __future__ import annotations

import enum
import random
from collections.abc import Callable
from dataclasses import dataclass, field

from .ids import GLOBAL_ADDRESS, NULL_ADDRESS

CLAIM_WAIT_S = 0.250
CANNOT_CLAIM_MAX_DELAY_S = 0.153
DYNAMIC_ADDRESSES = range(128, 248)


@dataclass(frozen=True)
class Name:
    """The 64-bit J1939 NAME. Lower numeric value = higher priority in contention."""

    identity_number: int = 0  # 21 bit
    manufacturer_code: int = 0  # 11 bit
    ecu_instance: int = 0  # 3 bit
    function_instance: int = 0  # 5 bit
    function: int = 0  # 8 bit
    vehicle_system: int = 0  # 7 bit
    vehicle_system_instance: int = 0  # 4 bit
    industry_group: int = 0  # 3 bit
    arbitrary_address_capable: bool = False
    reserved: int = 0  # 1 bit

    _FIELDS = (  # (attribute, first bit, length) of the NAME layout in J1939-81
        ("identity_number", 0, 21),
        ("manufacturer_code", 21, 11),
        ("ecu_instance", 32, 3),
        ("function_instance", 35, 5),
        ("function", 40, 8),
        ("reserved", 48, 1),
        ("vehicle_system", 49, 7),
        ("vehicle_system_instance", 56, 4),
        ("industry_group", 60, 3),
        ("arbitrary_address_capable", 63, 1),
    )

    # DBC signal name of each attribute in message AC
    SIGNALS = {
        "identity_number": "IdentityNumber",
        "manufacturer_code": "ManufacturerCode",
        "ecu_instance": "ECUInstance",
        "function_instance": "FunctionInstance",
        "function": "Function",
        "reserved": "NameReserved",
        "vehicle_system": "VehicleSystem",
        "vehicle_system_instance": "VehicleSystemInstance",
        "industry_group": "IndustryGroup",
        "arbitrary_address_capable": "ArbitraryAddressCapable",
    }

    def __post_init__(self) -> None:
        for attr, _, length in self._FIELDS:
            v = int(getattr(self, attr))
            if not 0 <= v < (1 << length):
                raise ValueError(f"NAME field {attr}={v} does not fit {length} bit")

    @property
    def value(self) -> int:
        """The NAME as a 64-bit integer (bit 0 = LSB of data byte 1)."""
        out = 0
        for attr, first, _ in self._FIELDS:
            out |= int(getattr(self, attr)) << first
        return out

    @classmethod
    def from_value(cls, value: int) -> Name:
        if not 0 <= value < (1 << 64):
            raise ValueError("NAME is a 64-bit unsigned number")
        kwargs: dict[str, int | bool] = {}
        for attr, first, length in cls._FIELDS:
            v = (value >> first) & ((1 << length) - 1)
            kwargs[attr] = bool(v) if attr == "arbitrary_address_capable" else v
        return cls(**kwargs)  # type: ignore[arg-type]

    @classmethod
    def from_signals(cls, values: dict[str, float | None]) -> Name:
        kwargs: dict[str, int | bool] = {}
        for attr, sig in cls.SIGNALS.items():
            v = int(values.get(sig) or 0)
            kwargs[attr] = bool(v) if attr == "arbitrary_address_capable" else v
        return cls(**kwargs)  # type: ignore[arg-type]

    def to_signals(self) -> dict[str, float | int | None]:
        return {sig: int(getattr(self, attr)) for attr, sig in self.SIGNALS.items()}

    @classmethod
    def parse(cls, text: str) -> Name:
        """NAME from a number string ("0x..." hex or decimal)."""
        return cls.from_value(int(text.strip(), 0))

    def __str__(self) -> str:
        return f"0x{self.value:016X}"


class ClaimState(enum.Enum):
    IDLE = "idle"
    CLAIMING = "claiming"  # claim sent, waiting 250 ms
    CLAIMED = "claimed"
    CANNOT_CLAIM = "cannot_claim"


@dataclass(frozen=True)
class ClaimAction:
    """Send Address Claimed with ``name`` from ``source`` at time ``at`` (monotonic seconds)."""

    source: int
    name: Name
    at: float


@dataclass
class AddressClaimer:
    """Address claim procedure of one controller application (CA)."""

    name: Name
    preferred_address: int
    label: str = ""
    rng: Callable[[], float] = field(default=random.random)
    state: ClaimState = ClaimState.IDLE
    address: int = NULL_ADDRESS
    claim_time: float = 0.0
    claims_sent: int = 0
    contentions_won: int = 0
    contentions_lost: int = 0
    address_changes: int = 0
    others: dict[int, int] = field(default_factory=dict)  # address -> NAME value

    def __post_init__(self) -> None:
        if not 0 <= self.preferred_address <= 253:
            raise ValueError(f"preferred address {self.preferred_address} not in 0..253")

    # -- queries -------------------------------------------------------------------------
    def can_transmit(self, now: float) -> bool:
        """Normal traffic allowed: claimed and 250 ms passed since the claim."""
        if self.state is ClaimState.CLAIMING and now - self.claim_time >= CLAIM_WAIT_S - 1e-9:
            self.state = ClaimState.CLAIMED
        return self.state is ClaimState.CLAIMED

    def owns(self, address: int) -> bool:
        """The CA currently holds (or is claiming) ``address``."""
        return self.state in (ClaimState.CLAIMING, ClaimState.CLAIMED) and address == self.address

    # -- events --------------------------------------------------------------------------
    def start(self, now: float) -> list[ClaimAction]:
        """Begin (or restart, e.g. after a bus reconnect) the claim of the preferred address."""
        self.others.clear()
        return self._claim(self.preferred_address, now)

    def on_request(self, destination: int | None, now: float) -> list[ClaimAction]:
        """A Request for Address Claimed arrived (to ``destination``)."""
        if self.state is ClaimState.IDLE:
            return []
        if self.state is ClaimState.CANNOT_CLAIM:
            if destination in (None, GLOBAL_ADDRESS):
                return [self._cannot_claim(now)]
            return []
        if destination in (None, GLOBAL_ADDRESS) or destination == self.address:
            self.claims_sent += 1
            return [ClaimAction(self.address, self.name, now)]
        return []

    def on_address_claimed(self, source: int, name_value: int, now: float) -> list[ClaimAction]:
        """Another CA sent Address Claimed (or Cannot Claim, source 254)."""
        if source == NULL_ADDRESS:
            return []
        if name_value == self.name.value:
            return []  # our own claim (echo) or an identical NAME: ignore
        self.others[source] = name_value
        if self.state not in (ClaimState.CLAIMING, ClaimState.CLAIMED) or source != self.address:
            return []
        if self.name.value < name_value:
            self.contentions_won += 1
            self.claims_sent += 1
            return [ClaimAction(self.address, self.name, now)]
        self.contentions_lost += 1
        if self.name.arbitrary_address_capable:
            for addr in DYNAMIC_ADDRESSES:
                if addr not in self.others and addr != self.address:
                    self.address_changes += 1
                    return self._claim(addr, now)
        self.state = ClaimState.CANNOT_CLAIM
        self.address = NULL_ADDRESS
        return [self._cannot_claim(now)]

    # -- helpers -------------------------------------------------------------------------
    def _claim(self, address: int, now: float) -> list[ClaimAction]:
        self.state = ClaimState.CLAIMING
        self.address = address
        self.claim_time = now
        self.claims_sent += 1
        return [ClaimAction(address, self.name, now)]

    def _cannot_claim(self, now: float) -> ClaimAction:
        self.claims_sent += 1
        return ClaimAction(NULL_ADDRESS, self.name, now + self.rng() * CANNOT_CLAIM_MAX_DELAY_S)

    def summary(self) -> dict[str, str | int]:
        return {
            "state": self.state.value,
            "address": self.address,
            "preferred_address": self.preferred_address,
            "name": str(self.name),
            "claims_sent": self.claims_sent,
            "contentions_won": self.contentions_won,
            "contentions_lost": self.contentions_lost,
            "address_changes": self.address_changes,
        }
