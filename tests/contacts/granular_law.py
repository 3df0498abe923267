"""Configs and contacts of the two contact laws for their tests (granular: LAMMPS pair granular's sub-models)."""

from __future__ import annotations

import ringlmp
from ringlmp.config import Config


def granular_config(sections: dict) -> Config:
    """`ringlmp.from_dict(sections)` with contact.law = "granular" unless the sections say otherwise."""
    data = {name: dict(values) for name, values in sections.items()}
    data.setdefault("contact", {}).setdefault("law", "granular")
    return ringlmp.from_dict(data)


def law_config(sections: dict, law: str) -> Config:
    """`sections` as a config of the contact law `law` ("granular" or "pkdgrav")."""
    return granular_config(sections) if law == "granular" else ringlmp.from_dict(sections)


def law_commands(config: Config):
    """The contacts of `config`'s law: the granular law's through LAMMPS's pair granular (+ cohesion/bridge), the
    pkdgrav law's through pair ring/contact pkdgrav."""
    from ringlmp.model.contacts.granular import granular_commands
    from ringlmp.model.contacts.pkdgrav import contact_commands

    return granular_commands(config) if config.physics.contact.law == "granular" else contact_commands(config)
