"""Monte Carlo campaigns: a nominal scenario, dispersions of its values, and the cases made from them.

``campaign`` loads and validates a campaign file, ``dists`` holds the distributions, ``cases`` makes the cases
(their seeds, values, scenario documents) and checks that the sim ran what a case asked for.
"""

from .campaign import Campaign, CampaignError, Dispersion, load
from .cases import Case, case_document, case_seeds, check_echo, make_case

__all__ = ["Campaign", "CampaignError", "Case", "Dispersion", "case_document", "case_seeds", "check_echo", "load",
           "make_case"]
