"""A run's contact law (config contact.law), one module per law, each with its config's numbers, its LAMMPS words
and the styles it needs: ``pkdgrav`` (pkdgrav's DoDEM, the law of the paper's runs; the default) and ``granular``
(LAMMPS pair granular's sub-models, ringlmp's law before it). docs/contact_model.md has both laws line by line.

Adding a law: a module here with contact_parameters(config, respa_inner) and contact_commands(config, respa_inner,
parameters) (the commands name the pair styles they need), its name in config.CONTACT_LAWS and in LAWS below, its
branch in plugins/pair_ring_contact.cpp, and its tests.
"""

from __future__ import annotations

from types import ModuleType

from ringlmp.config import Config
from ringlmp.model.contacts import granular, pkdgrav
from ringlmp.model.contacts.commands import ContactCommands

LAWS: dict[str, ModuleType] = {"pkdgrav": pkdgrav, "granular": granular}


def law_module(config: Config) -> ModuleType:
    """The module of `config`'s contact law."""
    return LAWS[config.physics.contact.law]


def contact_parameters(config: Config, respa_inner: int = 1):
    """The numbers of `config`'s contact law (history springs or steps for `respa_inner` contact steps per LAMMPS
    step)."""
    return law_module(config).contact_parameters(config, respa_inner)


def contact_commands(config: Config, respa_inner: int = 1, parameters=None) -> ContactCommands:
    """The LAMMPS pair sub-styles and pair_coeff lines of `config`'s contacts (parameters: the plan's numbers)."""
    return law_module(config).contact_commands(config, respa_inner, parameters)


__all__ = ["LAWS", "ContactCommands", "contact_commands", "contact_parameters", "law_module"]
