"""Scenario, study and gym documents as validated pydantic data: no OpenSim, no simulation objects."""
