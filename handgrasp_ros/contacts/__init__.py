"""Contacts between the hand's collision geometry and an object."""
