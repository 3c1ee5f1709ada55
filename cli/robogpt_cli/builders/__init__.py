"""Builders of the data files the services ship: they may use every service (the composition side)."""
