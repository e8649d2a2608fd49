"""How five IBEO Lux sensors see a scene, and how labeled datasets are made."""
