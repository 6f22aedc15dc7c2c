"""The state of a bogie's K wheels inside the kernel: each ``Wheel`` and ``StepContact`` field a K-vector (a
compile-time K, the leading wheel first), and the wheel k of them read or written as the single wheel's structs,
so that the stages every wheel runs on its own (:mod:`.stages`) take it as they take the single wheel."""

import functools

import taichi as ti

from .state import Member, StepContact, Wheel

WHEEL_FIELDS = ("z", "vz", "force", "omega", "creepage", "rail")
CONTACT_FIELDS = (
    "a",
    "b",
    "cx",
    "saturation",
    "p_peak",
    "x_contact",
    "two_point",
    "p_ellipse",
    "creep_force",
    "x_deposit",
)


@functools.cache
def wheels_type(k: int):
    """The K wheels' states (each ``Wheel`` field a K-vector, leading wheel first)."""
    return ti.types.struct(**{name: ti.types.vector(k, ti.f64) for name in WHEEL_FIELDS})


@functools.cache
def contacts_type(k: int):
    """The K wheels' step contacts (each ``StepContact`` field a K-vector)."""
    return ti.types.struct(**{name: ti.types.vector(k, ti.f64) for name in CONTACT_FIELDS})


WHEELS = {k: wheels_type(k) for k in (2, 3)}
CONTACTS = {k: contacts_type(k) for k in (2, 3)}
"""The struct types of 2 and 3 wheels (the kernel's compile-time counts beyond the single wheel)."""


@ti.func
def wheel_of(wheels: ti.template(), k: ti.template()) -> Wheel:
    return Wheel(
        z=wheels.z[k],
        vz=wheels.vz[k],
        force=wheels.force[k],
        omega=wheels.omega[k],
        creepage=wheels.creepage[k],
        rail=wheels.rail[k],
    )


@ti.func
def put_wheel(wheels: ti.template(), k: ti.template(), wheel: Wheel):
    wheels.z[k], wheels.vz[k], wheels.force[k] = wheel.z, wheel.vz, wheel.force
    wheels.omega[k], wheels.creepage[k], wheels.rail[k] = wheel.omega, wheel.creepage, wheel.rail


@ti.func
def contact_of(contacts: ti.template(), k: ti.template()) -> StepContact:
    return StepContact(
        a=contacts.a[k],
        b=contacts.b[k],
        cx=contacts.cx[k],
        saturation=contacts.saturation[k],
        p_peak=contacts.p_peak[k],
        x_contact=contacts.x_contact[k],
        two_point=contacts.two_point[k],
        p_ellipse=contacts.p_ellipse[k],
        creep_force=contacts.creep_force[k],
        x_deposit=contacts.x_deposit[k],
    )


@ti.func
def put_contact(contacts: ti.template(), k: ti.template(), contact: StepContact):
    contacts.a[k], contacts.b[k], contacts.cx[k] = contact.a, contact.b, contact.cx
    contacts.saturation[k], contacts.p_peak[k], contacts.x_contact[k] = (
        contact.saturation,
        contact.p_peak,
        contact.x_contact,
    )
    contacts.two_point[k], contacts.p_ellipse[k] = contact.two_point, contact.p_ellipse
    contacts.creep_force[k], contacts.x_deposit[k] = contact.creep_force, contact.x_deposit


@ti.func
def wheel_driven(p: Member, k: ti.template()) -> ti.i32:
    """Whether wheel k turns by the traction mode's torque or power (a driven axle of a driven vehicle)."""
    return p.driven and (p.driven_axle_mask >> k) & 1


@ti.func
def select_wheel(wheels: ti.template(), k: ti.i32, k_wheels: ti.template()) -> Wheel:
    """Wheel k's state for a runtime k (a loop over the wheels that the compiler keeps a loop, so that the stages
    it calls compile once, not K times): the K wheels' values copied where k names them."""
    wheel = wheel_of(wheels, 0)
    for j in ti.static(range(1, k_wheels)):
        if k == j:
            wheel = wheel_of(wheels, j)
    return wheel


@ti.func
def select_contact(contacts: ti.template(), k: ti.i32, k_wheels: ti.template()) -> StepContact:
    """Wheel k's step contact for a runtime k, as select_wheel."""
    contact = contact_of(contacts, 0)
    for j in ti.static(range(1, k_wheels)):
        if k == j:
            contact = contact_of(contacts, j)
    return contact
