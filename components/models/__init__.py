"""The physical models the components are made of (IGRF, ionosphere, atmosphere, Sun, orbit,
contactors, bare tether, impedance, conductor, thermal, battery, operating points, deflection, cooling).
"""
