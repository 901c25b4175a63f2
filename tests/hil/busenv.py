"""Paths shared by the bus tests: the build folder ($BUILD, default build) and its programs."""
import os

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.path.join(ROOT, os.environ.get('BUILD', 'build'))
DBC = os.path.join(ROOT, 'hil', 'bus', 'scara.dbc')
CANPEER = os.path.join(BUILD, 'host', 'hil', 'canpeer')
CODEC_HELPER = os.path.join(BUILD, 'host', 'hil', 'codec_helper')
LCM_URL = 'udpm://239.255.76.67:7667?ttl=0'


def private_lcm_url():
    """The tunnel's group on a port of its own: sessions running at the same time on this host
    (other tests, other users) must not hear each other's frames."""
    import random
    return f'udpm://239.255.76.67:{random.randint(20000, 60000)}?ttl=0'
