"""What the application and both adapters share on the wire: topic map, message definitions, CDR
codec, QoS profiles, signal layout, component loader; imports only ``components`` and libraries.
"""
