"""Example plug-ins of antenna-drake, in a package of their own: a controller and a sensor."""
