# Claims of the paper, the book and the project, as data, in one form: each entry is keyed by the
# experiment (params.yaml) whose metrics.json it is judged against, with `source`, `claim`, `checks`
# and an optional `note` (the settings). pipeline/claims.py parses this file (the validate stage
# refuses an unknown experiment, curve, metric or grid value with one line) and computes every
# verdict from the 95% intervals, in one vocabulary for all kinds: "reproduced", "not reproduced",
# "not resolved". A check names a `metric` (a dotted path for a nested one: index.index_vs_hr) and
# compares:
#   a (a curve) with b (another curve), op gt / lt: a's interval wholly above / below b's
#                      ("reproduced"), wholly on the other side ("not reproduced"), or the two
#                      overlap ("not resolved"); op lt_eq: a's interval at or below b's;
#   a with the number `value`, op at_least / at_most; op eq (no difference): "not reproduced" when
#                      the interval excludes the value, else "not resolved" (consistent with it,
#                      which an interval cannot establish);
#   in a sweep (no a): every point, against `value` or against the point `than` names (the grid
#                      values that differ: {planning_steps: 0} = no planning, the rest the same).
# `why` is the mechanism, printed only where the check does not hold. A hypothesis until an ablation measures it:
# a plain string is printed as "Why (not measured): ..."; a mapping {text, tests} names the tests that measure it,
# each a check in the form above (its text says the predicted direction) with an optional `experiment` (default: the
# claim's own), judged from the intervals and printed as "Why (measured: <test>: <verdict> (<numbers>)): ...". The
# validate stage refuses a test naming an experiment, curve or metric that does not exist, with one line.
paper-blocking:
  source: Sharma, Latent Learning in Agents, Fig. 5
  claim: >-
    After the short path is blocked, Dyna adapts and collects more reward than Q-learning.
  checks:
  - text: Dyna-Q gains more reward after the switch than Q-learning
    metric: reward_after_switch
    a: Dyna-Q
    op: gt
    b: Q-learning
  - text: Dyna-Q ends with more cumulative reward than Q-learning
    metric: final_cumulative_reward
    a: Dyna-Q
    op: gt
    b: Q-learning
  - text: Dyna-Q+ (our third curve) gains more after the switch than Dyna-Q
    metric: reward_after_switch
    a: Dyna-Q+
    op: gt
    b: Dyna-Q
  - text: prioritized sweeping (our addition, same n as Dyna-Q) gains more after the switch than Dyna-Q
    metric: reward_after_switch
    a: Prioritized sweeping
    op: gt
    b: Dyna-Q
    why:
      text: >-
        the tie rule of the queue, not the planning scheme. An earlier explanation here (prioritized sweeping plans
        only backwards from surprises, so the unvisited cells beyond the new gap are never touched and it keeps working
        the region below the wall) predicts the same stall whatever the tie rule, and the ablation refutes it (measured on sb-blocking's settings, alpha 1, gamma 0.95):
        among exactly equal priorities (everywhere with alpha 1 and a deterministic model, as priorities are then
        powers of gamma times (1 - gamma)) popping the lowest pair index first, the rule of every run before issue 24,
        stalls it, while random and first-in-first-out ties adapt several times as often. The book's box (p. 170)
        does not say which of equal priorities pops first; our default is random. Where even then it gains no more
        than Dyna-Q, both find the new gap only through exploratory steps into cells worth 0 (not measured for
        prioritized sweeping; for Dyna-Q see sb-blocking's adapted-fraction check)
      tests:
      - text: with ties popped lowest pair index first, fewer runs adapt than with random ties
        experiment: sb-blocking-ties
        metric: adapted_fraction
        a: Prioritized sweeping (ties index)
        op: lt
        b: Prioritized sweeping (ties random)
      - text: with ties popped lowest pair index first, fewer runs adapt than with first-in-first-out ties
        experiment: sb-blocking-ties
        metric: adapted_fraction
        a: Prioritized sweeping (ties index)
        op: lt
        b: Prioritized sweeping (ties fifo)
  - text: a smaller theta (1e-8 instead of 1e-4) lets prioritized sweeping gain more after the switch
    metric: reward_after_switch
    a: Prioritized sweeping (theta 1e-8)
    op: gt
    b: Prioritized sweeping
    why: >-
      theta decides which changes are too small to queue; in this maze the values along any path are at least
      gamma^20 (above 0.1), so lowering theta from 1e-4 to 1e-8 queues only changes too small to alter a greedy choice.
      Theta does matter on large mazes (sb-prioritized-sweeping: beyond about 180 moves from the goal nothing is ever
      queued)
  note: >-
    The paper states gamma 0.9 and learning rate 0.5 only; epsilon 0.1, 3000 steps and the switch at 1000 are Sutton
    & Barto's, k = 10 the common reference value for this maze, kappa 1e-4 as in sb-blocking. Planning pairs are
    drawn uniformly over the observed (s, a) pairs (the project's default; sb-blocking uses the book's state-then-action
    draw).
paper-shortcut:
  source: Sharma, Latent Learning in Agents, Fig. 6
  claim: When a shorter path opens, Dyna finds and uses it and outperforms Q-learning.
  checks:
  - text: Dyna-Q collects more reward after the switch than Q-learning
    metric: reward_after_switch
    a: Dyna-Q
    op: gt
    b: Q-learning
  - text: most Dyna-Q runs switch to the shortcut
    metric: switched_fraction
    a: Dyna-Q
    op: at_least
    value: 0.5
    why:
      text: >-
        nothing in Dyna-Q's model says the wall cell has opened: only an exploratory step into it can reveal the
        shortcut, and a greedy Dyna-Q agent on a well-learned long route rarely takes one there. Sutton & Barto (p. 168)
        report the same: Dyna-Q never switches to the shortcut. It is Dyna-Q+'s exploration bonus that finds it, so the
        paper's claim holds for Dyna-Q+, not for plain Dyna-Q
      tests:
      - text: with the bonus (Dyna-Q+, otherwise the same), more runs switch
        metric: switched_fraction
        a: Dyna-Q+
        op: gt
        b: Dyna-Q
  - text: most Dyna-Q+ runs switch to the shortcut
    metric: switched_fraction
    a: Dyna-Q+
    op: at_least
    value: 0.5
  note: >-
    Settings as in paper-blocking, with 6000 steps and the switch at 3000 (Sutton & Barto), kappa 1e-3.
sb-dyna-maze:
  source: Sutton & Barto (2018), Example 8.1, Figure 8.2, p. 165
  claim: >-
    The nonplanning agent takes about 25 episodes to reach (epsilon-)optimal performance, n = 5 about five and n
    = 50 about three.
  checks:
  - text: 50 planning steps plateau no later than 5
    metric: episodes_to_plateau
    a: 50 planning steps
    op: lt_eq
    b: 5 planning steps
  - text: 5 planning steps plateau earlier than none
    metric: episodes_to_plateau
    a: 5 planning steps
    op: lt
    b: 0 planning steps (direct RL only)
  - text: episode 2 is shorter with 50 planning steps than with 5
    metric: episode_2_steps
    a: 50 planning steps
    op: lt
    b: 5 planning steps
  note: >-
    The book gives the episodes to plateau by eye; ours is the first episode from which the mean curve stays within
    10% of its final level (definition in metrics.json).
sb-blocking:
  source: Sutton & Barto (2018), Example 8.2, Figure 8.4, p. 167
  claim: >-
    Both Dyna agents find the new path after the block; Dyna-Q+ finds it faster and ends ahead.
  checks:
  - text: Dyna-Q+ gains more reward after the switch than Dyna-Q
    metric: reward_after_switch
    a: Dyna-Q+
    op: gt
    b: Dyna-Q
  - text: nearly all Dyna-Q+ runs reach the goal through the new gap
    metric: adapted_fraction
    a: Dyna-Q+
    op: at_least
    value: 0.9
  - text: nearly all Dyna-Q runs reach the goal through the new gap
    metric: adapted_fraction
    a: Dyna-Q
    op: at_least
    value: 0.9
    why:
      text: >-
        after the block the values below the wall stay positive for a long time (planning lowers them only by a factor
        gamma per backup around the loops the model now holds), while the cells beyond the new gap were never visited
        and are worth 0; a greedy agent that steps into the gap finds nothing better than what it left and turns back,
        so reaching the goal that way takes a run of exploratory steps through unvisited cells, and within the 2000
        steps left many runs never complete it. The book's curve is an average over runs and its text does not say
        that every run recovers. Two predictions: given time (10000 steps after the switch instead of 2000) nearly
        all runs get there; and with optimistic initial values (Q = 1 for every pair not yet updated, above any
        return here) the unvisited cells beyond the gap draw the agent on instead of turning it back. Where the first
        fails, a further hypothesis (not measured): the values below the wall shrink by gamma per backup but stay
        above 0, so greedy choices go on following their order inside the dead region instead of tying and wandering
      tests:
      - text: with 10000 steps after the switch, nearly all Dyna-Q runs adapt
        experiment: ablation-blocking-long
        metric: adapted_fraction
        a: Dyna-Q
        op: at_least
        value: 0.9
      - text: with Q starting at 1 (optimistic), more Dyna-Q runs adapt within the 2000 steps
        experiment: ablation-blocking-optimistic
        metric: adapted_fraction
        a: Dyna-Q (Q starts at 1)
        op: gt
        b: Dyna-Q
      - text: with Q starting at 1, nearly all Dyna-Q runs adapt within the 2000 steps
        experiment: ablation-blocking-optimistic
        metric: adapted_fraction
        a: Dyna-Q (Q starts at 1)
        op: at_least
        value: 0.9
  - text: prioritized sweeping (our addition, same n as Dyna-Q) gains more after the switch than Dyna-Q
    metric: reward_after_switch
    a: Prioritized sweeping
    op: gt
    b: Dyna-Q
    why:
      text: >-
        the tie rule of the queue, not the planning scheme. An earlier explanation here (prioritized sweeping plans
        only backwards from surprises, so the unvisited cells beyond the new gap are never touched and it keeps working
        the region below the wall) predicts the same stall whatever the tie rule, and the ablation refutes it:
        among exactly equal priorities (everywhere with alpha 1 and a deterministic model, as priorities are then
        powers of gamma times (1 - gamma)) popping the lowest pair index first, the rule of every run before issue 24,
        stalls it, while random and first-in-first-out ties adapt several times as often. The book's box (p. 170)
        does not say which of equal priorities pops first; our default is random. Where even then it gains no more
        than Dyna-Q, both find the new gap only through exploratory steps into cells worth 0 (not measured for
        prioritized sweeping; for Dyna-Q see sb-blocking's adapted-fraction check)
      tests:
      - text: with ties popped lowest pair index first, fewer runs adapt than with random ties
        experiment: sb-blocking-ties
        metric: adapted_fraction
        a: Prioritized sweeping (ties index)
        op: lt
        b: Prioritized sweeping (ties random)
      - text: with ties popped lowest pair index first, fewer runs adapt than with first-in-first-out ties
        experiment: sb-blocking-ties
        metric: adapted_fraction
        a: Prioritized sweeping (ties index)
        op: lt
        b: Prioritized sweeping (ties fifo)
  - text: a smaller theta (1e-8 instead of 1e-4) lets prioritized sweeping gain more after the switch
    metric: reward_after_switch
    a: Prioritized sweeping (theta 1e-8)
    op: gt
    b: Prioritized sweeping
    why: >-
      theta decides which changes are too small to queue; in this maze the values along any path are at least
      gamma^20 (above 0.1), so lowering theta from 1e-4 to 1e-8 queues only changes too small to alter a greedy choice.
      Theta does matter on large mazes (sb-prioritized-sweeping: beyond about 180 moves from the goal nothing is ever
      queued)
  note: >-
    The book does not state alpha, k or kappa; alpha 1.0, k 10, kappa 1e-4 are the common reference implementation's
    values. Planning draws as the book's box does (a random observed state, then a random action tried there). Q-learning
    is our addition.
sb-blocking-ties:
  source: >-
    Issue 24: an independent reimplementation of Sutton & Barto's prioritized sweeping (section 8.4, p. 170) on
    sb-blocking, which matched our numbers only with ties popped lowest pair index first
  claim: >-
    The tie rule among equal priorities decides how prioritized sweeping adapts after the block: with the lowest pair
    index first it rarely finds the new gap; breaking ties at random or first in, first out, it adapts more often and
    gains more reward after the switch.
  checks:
  - text: with ties by lowest pair index, fewer runs reach the goal through the new gap than with random ties
    metric: adapted_fraction
    a: Prioritized sweeping (ties index)
    op: lt
    b: Prioritized sweeping (ties random)
  - text: with ties by lowest pair index, fewer runs reach the goal through the new gap than with fifo ties
    metric: adapted_fraction
    a: Prioritized sweeping (ties index)
    op: lt
    b: Prioritized sweeping (ties fifo)
  - text: with ties by lowest pair index, less reward after the switch than with random ties
    metric: reward_after_switch
    a: Prioritized sweeping (ties index)
    op: lt
    b: Prioritized sweeping (ties random)
  - text: with ties by lowest pair index, less reward after the switch than with fifo ties
    metric: reward_after_switch
    a: Prioritized sweeping (ties index)
    op: lt
    b: Prioritized sweeping (ties fifo)
  note: >-
    sb-blocking's maze, settings and seed (alpha 1.0, gamma 0.95, epsilon 0.1, n 10, theta 1e-4): its Dyna-Q and its
    prioritized sweeping (random ties, the default) are the same runs. fifo counts a push that raises a queued pair's
    priority as queueing it anew; the predecessors of an updated pair are queued in ascending pair index.
sb-shortcut:
  source: Sutton & Barto (2018), Example 8.3, Figure 8.5, p. 168
  claim: Dyna-Q+ switches to the shortcut; Dyna-Q never does within the 6000 steps.
  checks:
  - text: most Dyna-Q+ runs switch to the shortcut
    metric: switched_fraction
    a: Dyna-Q+
    op: at_least
    value: 0.5
  - text: Dyna-Q (almost) never switches to the shortcut
    metric: switched_fraction
    a: Dyna-Q
    op: at_most
    value: 0.1
  - text: Dyna-Q+ gains more reward after the switch than Dyna-Q
    metric: reward_after_switch
    a: Dyna-Q+
    op: gt
    b: Dyna-Q
  - text: prioritized sweeping (our addition, same n as Dyna-Q) (almost) never switches to the shortcut either
    metric: switched_fraction
    a: Prioritized sweeping
    op: at_most
    value: 0.1
  note: >-
    alpha 1.0, k 50, kappa 1e-3: reference values, not stated in the book. Planning as the book's box.
sb-prioritized-sweeping:
  source: Sutton & Barto (2018), Example 8.4, p. 170-171
  claim: >-
    On mazes of increasing resolution, prioritized sweeping finds the optimal solution 5 to 10 times faster (in
    updates) than unprioritized Dyna-Q.
  checks:
  - text: at f = 1, Dyna-Q needs at least 5 times the updates of prioritized sweeping
    metric: ratio
    a: f = 1
    op: at_least
    value: 5
  - text: at f = 2, Dyna-Q needs at least 5 times the updates of prioritized sweeping
    metric: ratio
    a: f = 2
    op: at_least
    value: 5
    why:
      text: >-
        the ratio is (Dyna-Q's n + 1 = 6 updates per real step over prioritized sweeping's) x (Dyna-Q's real steps
        over prioritized sweeping's). As the maze grows prioritized sweeping's queue holds more, so it does more
        updates per real step than at f = 1 (the first factor falls), and it needs no fewer real steps than Dyna-Q
        (the second factor is at most 1)
      tests:
      - text: at f = 2 prioritized sweeping does more updates per real step than at f = 1
        metric: den_updates_per_step
        a: f = 2
        op: gt
        b: f = 1
      - text: at f = 2 prioritized sweeping needs no fewer real steps than Dyna-Q (steps ratio at most 1)
        metric: steps_ratio
        a: f = 2
        op: at_most
        value: 1
  - text: at f = 3, Dyna-Q needs at least 5 times the updates of prioritized sweeping
    metric: ratio
    a: f = 3
    op: at_least
    value: 5
    why:
      text: >-
        the ratio is (Dyna-Q's n + 1 = 6 updates per real step over prioritized sweeping's) x (Dyna-Q's real steps
        over prioritized sweeping's). As the maze grows prioritized sweeping's queue holds more, so it does more
        updates per real step than at f = 1 (the first factor falls), and it needs no fewer real steps than Dyna-Q
        (the second factor is at most 1)
      tests:
      - text: at f = 3 prioritized sweeping does more updates per real step than at f = 1
        metric: den_updates_per_step
        a: f = 3
        op: gt
        b: f = 1
      - text: at f = 3 prioritized sweeping needs no fewer real steps than Dyna-Q (steps ratio at most 1)
        metric: steps_ratio
        a: f = 3
        op: at_most
        value: 1
  - text: at f = 4, Dyna-Q needs at least 5 times the updates of prioritized sweeping
    metric: ratio
    a: f = 4
    op: at_least
    value: 5
    why:
      text: >-
        the ratio is (Dyna-Q's n + 1 = 6 updates per real step over prioritized sweeping's) x (Dyna-Q's real steps
        over prioritized sweeping's). As the maze grows prioritized sweeping's queue holds more, so it does more
        updates per real step than at f = 1 (the first factor falls), and it needs no fewer real steps than Dyna-Q
        (the second factor is at most 1)
      tests:
      - text: at f = 4 prioritized sweeping does more updates per real step than at f = 1
        metric: den_updates_per_step
        a: f = 4
        op: gt
        b: f = 1
      - text: at f = 4 prioritized sweeping needs no fewer real steps than Dyna-Q (steps ratio at most 1)
        metric: steps_ratio
        a: f = 4
        op: at_most
        value: 1
  - text: at f = 6, Dyna-Q needs at least 5 times the updates of prioritized sweeping
    metric: ratio
    a: f = 6
    op: at_least
    value: 5
    why:
      text: >-
        the ratio is (Dyna-Q's n + 1 = 6 updates per real step over prioritized sweeping's) x (Dyna-Q's real steps
        over prioritized sweeping's). As the maze grows prioritized sweeping's queue holds more, so it does more
        updates per real step than at f = 1 (the first factor falls), and it needs no fewer real steps than Dyna-Q
        (the second factor is at most 1)
      tests:
      - text: at f = 6 prioritized sweeping does more updates per real step than at f = 1
        metric: den_updates_per_step
        a: f = 6
        op: gt
        b: f = 1
      - text: at f = 6 prioritized sweeping needs no fewer real steps than Dyna-Q (steps ratio at most 1)
        metric: steps_ratio
        a: f = 6
        op: at_most
        value: 1
  - text: at f = 8, Dyna-Q needs at least 5 times the updates of prioritized sweeping
    metric: ratio
    a: f = 8
    op: at_least
    value: 5
    why:
      text: >-
        the ratio is (Dyna-Q's n + 1 = 6 updates per real step over prioritized sweeping's) x (Dyna-Q's real steps
        over prioritized sweeping's). As the maze grows prioritized sweeping's queue holds more, so it does more
        updates per real step than at f = 1 (the first factor falls), and it needs no fewer real steps than Dyna-Q
        (the second factor is at most 1)
      tests:
      - text: at f = 8 prioritized sweeping does more updates per real step than at f = 1
        metric: den_updates_per_step
        a: f = 8
        op: gt
        b: f = 1
      - text: at f = 8 prioritized sweeping needs no fewer real steps than Dyna-Q (steps ratio at most 1)
        metric: steps_ratio
        a: f = 8
        op: at_most
        value: 1
  - text: at f = 12, Dyna-Q needs at least 5 times the updates of prioritized sweeping
    metric: ratio
    a: f = 12
    op: at_least
    value: 5
    why:
      text: >-
        no prioritized-sweeping run reaches the optimum, so there is no ratio: a pair is queued only when its
        priority exceeds theta, and Q of a pair d moves from the goal is at most gamma^(d-1), so with theta 1e-4 and
        gamma 0.95 nothing more than about 180 moves from the goal is ever queued (the start is 167 moves from
        it here). Prediction: with theta 1e-6 (horizon about 269 moves) the runs reach it
      tests:
      - text: with theta 1e-6, most prioritized-sweeping runs reach the optimum at f = 12
        experiment: ablation-ps-theta
        metric: den_reached_fraction
        a: f = 12
        op: at_least
        value: 0.5
  - text: at f = 16, Dyna-Q needs at least 5 times the updates of prioritized sweeping
    metric: ratio
    a: f = 16
    op: at_least
    value: 5
    why:
      text: >-
        no prioritized-sweeping run reaches the optimum, so there is no ratio: a pair is queued only when its
        priority exceeds theta, and Q of a pair d moves from the goal is at most gamma^(d-1), so with theta 1e-4 and
        gamma 0.95 nothing more than about 180 moves from the goal is ever queued (the start is 223 moves from
        it here). Prediction: with theta 1e-6 (horizon about 269 moves) the runs reach it
      tests:
      - text: with theta 1e-6, most prioritized-sweeping runs reach the optimum at f = 16
        experiment: ablation-ps-theta
        metric: den_reached_fraction
        a: f = 16
        op: at_least
        value: 0.5
  - text: at f = 1 the factor is at most 10
    metric: ratio
    a: f = 1
    op: at_most
    value: 10
  note: >-
    alpha 0.5, gamma 0.95, epsilon 0.1, n = 5, theta 1e-4 (the common reproduction's values);
    Dyna-Q plans as the book's box (a random observed state, then a tried action); "optimal" = the greedy path from
    the start within 1.2 x the BFS shortest path, checked at every episode end; updates count every Q-update (real
    and planning); prioritized sweeping's all come off its queue. Runs per size: see params.yaml.
latent-tmaze: &latent-expected
  source: issue 5, the project's expectations, to be shown or refuted by the numbers
  claim: >-
    Dyna-Q's HNR-R falls to HR's level or below at once; Q-learning's HNR-R learns like a naive agent once
    rewarded; so the index vs HNR separates Dyna-Q from Q-learning.
  checks:
  - text: Dyna-Q's HNR-R falls to HR's level or below at once (HNR-R minus HR errors on the trial after its first reward)
    metric: hnr_r_minus_hr.trial_onset_plus_1
    a: Dyna-Q
    op: at_most
    value: 0
  - text: Q-learning's HNR-R learns like a naive agent once rewarded (index vs HR)
    metric: index.index_vs_hr
    a: Q-learning
    op: eq
    value: 0
  - text: index vs HNR separates Dyna-Q from Q-learning
    metric: index.index_vs_hnr
    a: Dyna-Q
    op: gt
    b: Q-learning
latent-tmaze-sr: *latent-expected
latent-tolman-honzik:
  source: issue 5, the project's expectations, to be shown or refuted by the numbers
  claim: >-
    Dyna-Q's HNR-R falls to HR's level or below at once; Q-learning's HNR-R learns like a naive agent once
    rewarded; so the index vs HNR separates Dyna-Q from Q-learning.
  checks:
  - text: Dyna-Q's HNR-R falls to HR's level or below at once (HNR-R minus HR errors on the trial after its first reward)
    metric: hnr_r_minus_hr.trial_onset_plus_1
    a: Dyna-Q
    op: at_most
    value: 0
    why:
      text: >-
        in the 14-unit maze the one reward has to be carried back 42 moves by k = 10 planning updates a real step,
        drawn uniformly over the whole model, which after ten unrewarded trials holds nearly every pair, while HR has
        had eleven rewarded trials by then; so on the trial after its first reward HNR-R's values do not yet reach
        back to the start. Prediction: with k = 500 (enough to carry the reward through the model within a few real
        steps) HNR-R falls to HR's level
      tests:
      - text: with k = 500, HNR-R minus HR on that trial is smaller than with k = 10
        experiment: ablation-latent-planning
        metric: hnr_r_minus_hr.trial_onset_plus_1
        a: Dyna-Q k 500
        op: lt
        b: Dyna-Q
      - text: with k = 500, HNR-R is at HR's level or below on that trial
        experiment: ablation-latent-planning
        metric: hnr_r_minus_hr.trial_onset_plus_1
        a: Dyna-Q k 500
        op: at_most
        value: 0
  - text: Q-learning's HNR-R learns like a naive agent once rewarded (index vs HR)
    metric: index.index_vs_hr
    a: Q-learning
    op: eq
    value: 0
  - text: index vs HNR separates Dyna-Q from Q-learning
    metric: index.index_vs_hnr
    a: Dyna-Q
    op: gt
    b: Q-learning
  - text: >-
      (issue 24) Dyna-Q's ten unrewarded trials neither help nor hurt it against HR's one once its model is complete
      (index vs HR 0)
    metric: index.index_vs_hr
    a: Dyna-Q
    op: eq
    value: 0
    why:
      text: >-
        where index vs HR is below 0 (HNR-R doing worse after its first reward than HR after its first; Dyna-Q+ here,
        Dyna-Q at k 5 to 50 in the sensitivity table), the hypothesis is that the k planning updates of a step are
        spread over the whole model: ten unrewarded trials have filled it with more pairs, and given each cell more
        predecessors, than HR's one trial, so fewer of those updates carry the new reward back along the path. The
        ablation isolates it by planning enough for the spread not to matter: with k = 500 every pair of either
        model is updated many times within a few real steps, so the prediction is an index vs HR no lower than at
        k = 10, and not below 0
      tests:
      - text: with k = 500, index vs HR is above its value at k = 10
        experiment: ablation-latent-planning
        metric: index.index_vs_hr
        a: Dyna-Q k 500
        op: gt
        b: Dyna-Q
      - text: with k = 500, index vs HR is at least 0
        experiment: ablation-latent-planning
        metric: index.index_vs_hr
        a: Dyna-Q k 500
        op: at_least
        value: 0
sweep-blocking:
  source: Sutton & Barto (2018), Example 8.2, Figure 8.4, p. 167; Sharma, Fig. 5
  claim: >-
    After the short path is blocked, Dyna-Q finds the new one and gains over Q-learning; asked here at every k and
    epsilon.
  checks:
  - text: nearly all runs reach the goal through the new gap (sb-blocking's check)
    metric: adapted_fraction
    op: at_least
    value: 0.9
    why:
      text: >-
        as in sb-blocking: the cells beyond the new gap were never visited and are worth 0, while the values below the
        wall stay above 0, so a greedy step into the gap is undone; more planning (k) lowers the old values faster but
        cannot raise the new ones, and more exploration (epsilon) helps only slowly. The ablation tests it at
        sb-blocking's point of this grid (k 10, epsilon 0.1)
      tests:
      - text: with Q starting at 1 (optimistic), nearly all Dyna-Q runs adapt at k 10, epsilon 0.1
        experiment: ablation-blocking-optimistic
        metric: adapted_fraction
        a: Dyna-Q (Q starts at 1)
        op: at_least
        value: 0.9
  - text: more reward after the switch than with no planning (k = 0, which is Q-learning) at the same epsilon
    metric: reward_after_switch
    op: gt
    than: {planning_steps: 0}
sweep-shortcut:
  source: Sutton & Barto (2018), Example 8.3, Figure 8.5, p. 168
  claim: >-
    Dyna-Q+'s exploration bonus makes it switch to the shortcut, and the reward it gains pays for the exploration;
    asked here at every kappa and k.
  checks:
  - text: most runs switch to the shortcut (sb-shortcut's check)
    metric: switched_fraction
    op: at_least
    value: 0.5
  - text: more reward in the 6000 steps than with no bonus (kappa = 0) at the same k
    metric: final_cumulative_reward
    op: gt
    than: {kappa: 0}
    why: >-
      a large bonus (kappa 0.01 and 0.1: kappa sqrt(tau) reaches the goal's reward of 1 after 10^4 and 10^2 steps
      untried) keeps sending the agent to explore long-untried pairs all the time, which costs more reward than the
      shortcut gains
sweep-latent:
  source: Tolman & Honzik (1930); Sharma, Latent Learning in Agents
  claim: >-
    A learner with a model shows latent learning (once rewarded, the group that explored unrewarded makes fewer
    errors), and it is the model that does it; asked here at every k and alpha.
  checks:
  - text: a higher index vs HNR than with no planning (k = 0, which is Q-learning) at the same alpha
    metric: latent_index_vs_hnr
    op: gt
    than: {planning_steps: 0}
  - text: a higher index vs HR than with no planning (k = 0) at the same alpha
    metric: latent_index_vs_hr
    op: gt
    than: {planning_steps: 0}
    why: >-
      HR's first trial in this maze visits most of the cells (latent-tolman-honzik's section gives the share), so HR's model is
      nearly as complete as HNR-R's after ten unrewarded trials, and what the unrewarded trials add cannot show as a
      lead over HR (index vs HNR, above, is the measure that separates the agents)
stochastic-dyna-maze:
  source: Sharma, Latent Learning in Agents, section 6 (Future Work)
  claim: >-
    "It would be interesting to see the performance of these approaches in a non-deterministic world. Also, the use of
    a probabilistic approach in determining hypothetical experiences in Dyna would probably yield more efficient
    results."
  checks:
  - text: at slip 0.3, Dyna-Q (k 5, last-seen model) still ends closer to the limit than Q-learning
    metric: fraction_of_limit
    a: Dyna-Q last k5 @ slip 0.3
    op: gt
    b: Q-learning @ slip 0.3
  - text: at slip 0.3 and k 50, the expected model earns more per real step than the last-seen model
    metric: fraction_of_limit
    a: Dyna-Q expected k50 @ slip 0.3
    op: gt
    b: Dyna-Q last k50 @ slip 0.3
  - text: at slip 0.3 and k 50, the expected model's values are nearer V* than the last-seen model's
    metric: value_error_mean
    a: Dyna-Q expected k50 @ slip 0.3
    op: lt
    b: Dyna-Q last k50 @ slip 0.3
  - text: already after 1000 steps (slip 0.3, k 50), the expected model's values are nearer V* than the last-seen model's
    metric: value_error_mean_at_1000
    a: Dyna-Q expected k50 @ slip 0.3
    op: lt
    b: Dyna-Q last k50 @ slip 0.3
    why: >-
      after 1000 steps most values still lie below V* (planning from Q = 0 has not yet carried the goal's value
      everywhere), and the last-seen model's optimism, a lucky outcome kept as certain, fills that gap faster than the
      counts do; its bias (values above V*, shown on a tiny maze in tests/test_stochastic.py) only dominates once the
      values have converged, as at the end of the run (the check above)
  - text: at slip 0.3 and k 50, the sample model earns more reward per Q-update than the last-seen model
    metric: reward_per_million_updates
    a: Dyna-Q sample k50 @ slip 0.3
    op: gt
    b: Dyna-Q last k50 @ slip 0.3
  - text: at slip 0.3 and k 50, an expected update buys more reward than a sample update
    metric: reward_per_million_updates
    a: Dyna-Q expected k50 @ slip 0.3
    op: gt
    b: Dyna-Q sample k50 @ slip 0.3
    why: >-
      both plan from the same counts and each update counts one, so per update they differ only by the sampling noise
      of the sample update, which 50 updates a step largely average out. Counted by computation instead (an expected
      update reads every outcome, up to 5; S&B Fig 8.7), sample is ahead: benchmarks/throughput.py prints the ns per
      update of each
  note: >-
    Fig 8.2's protocol (alpha 0.1, gamma 0.95, epsilon 0.1, 50 episodes, the book's state-then-action planning draw) at
    slip 0, 0.1, 0.2, 0.3. With slip 0 the three models give identical runs (tested bit for bit). The limit is the
    reward per step of the slippery maze's optimal policy followed with epsilon 0.1 (value iteration).
stochastic-blocking:
  source: Sharma, Latent Learning in Agents, section 6 (Future Work), on the paper's Fig. 5
  claim: >-
    In a non-deterministic world Dyna still adapts to the blocked path better than Q-learning, and a probabilistic
    model yields more efficient results.
  checks:
  - text: at slip 0.2, Dyna-Q (last-seen model) gains more reward after the switch than Q-learning
    metric: reward_after_switch
    a: Dyna-Q last @ slip 0.2
    op: gt
    b: Q-learning @ slip 0.2
  - text: at slip 0.2, the expected model gains more after the switch than the last-seen model
    metric: reward_after_switch
    a: Dyna-Q expected @ slip 0.2
    op: gt
    b: Dyna-Q last @ slip 0.2
    why:
      text: >-
        plain counts (model_decay 1) do not forget: the pair that used to pass the gap keeps predicting it, with
        probability m / (n + m) for the blocked outcome after m visits since the switch against n before, so
        planning keeps valuing the old route; a last-seen model forgets it at the first visit
      tests:
      - text: counts that forget (model_decay 0.9, otherwise the same) gain more after the switch
        metric: reward_after_switch
        a: Dyna-Q expected decay 0.9 @ slip 0.2
        op: gt
        b: Dyna-Q expected @ slip 0.2
  - text: at slip 0.2, forgetting (model_decay 0.9) restores the expected model's adaptation
    metric: reward_after_switch
    a: Dyna-Q expected decay 0.9 @ slip 0.2
    op: gt
    b: Dyna-Q expected @ slip 0.2
  - text: at slip 0.2, Dyna-Q+ with the sample model gains more after the switch than with the last-seen model
    metric: reward_after_switch
    a: Dyna-Q+ sample @ slip 0.2
    op: gt
    b: Dyna-Q+ last @ slip 0.2
    why:
      text: >-
        the bonus sends the agent back to the old route but its counts there keep the old outcome (no decay), so
        planning goes on predicting the blocked gap is open
      tests:
      - text: counts that forget (model_decay 0.9, otherwise the same) gain more after the switch
        metric: reward_after_switch
        a: Dyna-Q+ sample decay 0.9 @ slip 0.2
        op: gt
        b: Dyna-Q+ sample @ slip 0.2
  note: >-
    The paper's Fig. 5 settings (gamma 0.9, alpha 0.5, k 10, epsilon 0.1, 3000 steps, switch at 1000, kappa 1e-4)
    at slip 0.1 and 0.2.
stochastic-shortcut:
  source: Sharma, Latent Learning in Agents, section 6 (Future Work), on the paper's Fig. 6
  claim: >-
    In a non-deterministic world Dyna-Q+ still finds the shortcut, and a probabilistic model yields more efficient
    results.
  checks:
  - text: at slip 0.2, most Dyna-Q+ runs (last-seen model) switch to the shortcut
    metric: switched_fraction
    a: Dyna-Q+ last @ slip 0.2
    op: at_least
    value: 0.5
  - text: at slip 0.2, Dyna-Q+ with the sample model gains more after the switch than with the last-seen model
    metric: reward_after_switch
    a: Dyna-Q+ sample @ slip 0.2
    op: gt
    b: Dyna-Q+ last @ slip 0.2
  - text: at slip 0.2, Dyna-Q with the expected model gains more after the switch than with the last-seen model
    metric: reward_after_switch
    a: Dyna-Q expected @ slip 0.2
    op: gt
    b: Dyna-Q last @ slip 0.2
  - text: at slip 0.2, Dyna-Q (last-seen model) gains more after the switch than Q-learning
    metric: reward_after_switch
    a: Dyna-Q last @ slip 0.2
    op: gt
    b: Q-learning @ slip 0.2
    why:
      text: >-
        as at slip 0 (paper-shortcut), Q-learning, still slow on the long route at the switch, explores into the
        shortcut while Dyna-Q keeps its well-learned long route; the slip lowers the long route's reward rate enough
        that Q-learning's shortcut catches up with Dyna-Q's planning (the second part is not measured)
      tests:
      - text: more Q-learning runs than Dyna-Q runs switch to the shortcut
        metric: switched_fraction
        a: Q-learning @ slip 0.2
        op: gt
        b: Dyna-Q last @ slip 0.2
  note: >-
    The paper's Fig. 6 settings (gamma 0.9, alpha 0.5, k 10, epsilon 0.1, 6000 steps, switch at 3000, kappa 1e-3)
    at slip 0.1 and 0.2.
momennejad-2017:
  source: >-
    Momennejad, Russek, Cheong, Botvinick, Daw & Gershman (2017), Nature Human Behaviour 1: 680-692, the models'
    predictions (the paper's model comparison; its abstract: the SR predicts insensitivity to changes in the sequence of
    events but flexible adjustment to changes in reward) and the human result (reward revaluation larger than transition
    revaluation)
  claim: >-
    A model-free learner revalues neither after a reward change nor after a transition change; SR-TD revalues after a
    reward change but not after a transition change; a model-based learner revalues after both, and so does SR-Dyna,
    through replay, to the degree its replay reaches the changed states. People revalue after both, more after a reward
    change than after a transition change.
  checks:
  - text: Q-learning (model-free) does not revalue after a reward change (score minus control at most 1)
    metric: reward_minus_control
    a: Q-learning
    op: at_most
    value: 1
  - text: Q-learning does not revalue after a transition change
    metric: transition_minus_control
    a: Q-learning
    op: at_most
    value: 1
  - text: SR-TD revalues after a reward change (score minus control at least 1)
    metric: reward_minus_control
    a: SR-TD
    op: at_least
    value: 1
  - text: SR-TD does not revalue after a transition change
    metric: transition_minus_control
    a: SR-TD
    op: at_most
    value: 1
  - text: Dyna-Q (model-based, by replay of its learned model) revalues after a reward change
    metric: reward_minus_control
    a: Dyna-Q
    op: at_least
    value: 1
  - text: Dyna-Q revalues after a transition change
    metric: transition_minus_control
    a: Dyna-Q
    op: at_least
    value: 1
  - text: SR-Dyna (k 10) revalues after a reward change
    metric: reward_minus_control
    a: SR-Dyna
    op: at_least
    value: 1
  - text: SR-Dyna (k 10) revalues after a transition change too, through replay
    metric: transition_minus_control
    a: SR-Dyna
    op: at_least
    value: 1
  - text: SR-MB (the SR recomputed from a learned model) revalues after a reward change
    metric: reward_minus_control
    a: SR-MB
    op: at_least
    value: 1
  - text: SR-MB revalues after a transition change too, through its learned model
    metric: transition_minus_control
    a: SR-MB
    op: at_least
    value: 1
  - text: the model-based agent (value iteration on its learned model) revalues after a reward change
    metric: reward_minus_control
    a: Model-based (value iteration)
    op: at_least
    value: 1
  - text: the model-based agent revalues after a transition change
    metric: transition_minus_control
    a: Model-based (value iteration)
    op: at_least
    value: 1
  - text: prioritized sweeping (model-based) revalues after a reward change
    metric: reward_minus_control
    a: Prioritized sweeping
    op: at_least
    value: 1
  - text: prioritized sweeping revalues after a transition change
    metric: transition_minus_control
    a: Prioritized sweeping
    op: at_least
    value: 1
  - text: the human pattern, reward revaluation larger than transition revaluation, in SR-TD
    metric: reward_minus_transition
    a: SR-TD
    op: at_least
    value: 1
  - text: the human pattern, reward revaluation larger than transition revaluation, in Dyna-Q
    metric: reward_minus_transition
    a: Dyna-Q
    op: at_least
    value: 1
    why: >-
      with 10 planning updates a step and a deterministic model, Dyna-Q's replay propagates a changed transition as
      fully as a changed reward; the paper's human pattern (transition revaluation present but smaller) is that of a
      learner whose replay is limited (SR-Dyna at k 1, the next checks)
  - text: the human pattern, reward revaluation larger than transition revaluation, in SR-Dyna with one replay a step
    metric: reward_minus_transition
    a: SR-Dyna (k 1)
    op: at_least
    value: 1
  - text: the human pattern's other half, transition revaluation present, in SR-Dyna with one replay a step
    metric: transition_minus_control
    a: SR-Dyna (k 1)
    op: at_least
    value: 1
  - text: the human pattern's other half, transition revaluation present though smaller, in SR-TD
    metric: transition_minus_control
    a: SR-TD
    op: at_least
    value: 1
    why: >-
      SR-TD updates M only for the states it visits; in relearning it never visits states 1 and 2, so their successor
      rows still predict the old end states; people's partial transition revaluation needs more than pure SR-TD
      (replay or a model), as the paper reads it (its text on this was not verified here)
  note: >-
    Revaluation score per run: preference V(1) - V(2) at the end of learning minus at test; every check compares a
    condition with the control (or two conditions) paired by run. The threshold 1 is ours: on this scale a learner that
    has fully revalued scores about 2 x 0.9 x (10 - 1) = 16.2 (rewards 10 and 1, gamma 0.9), so 1 is about 6% of a full
    revaluation. Trial counts and parameters are ours (params.yaml). The per-agent readings follow the paper's abstract
    and the issue's summary of its model comparison; its text on SR-Dyna's degree of transition revaluation could not
    be read here (not verified).
# Russek et al. (2017), PLOS Comput Biol 13(9): e1005768 (issue 23). Fig. 6's caption, as read (journals.plos.org,
# figure g006): "Both SR-Dyna (a) and Dyna-Q (b) can solve all 3 tasks when a sufficient number of samples [are]
# backed up. c) Without a sufficient number of samples, SR-Dyna can still solve the latent learning task. d) Without
# a sufficient number of samples, Dyna-Q cannot solve any of the 3 tasks." "Sufficient" and "without" are the
# authors' scripts' 10000 and 10 offline samples (run simulations/test_params_dynaQ_high.m, _low.m); we judge the
# claim at those two counts and show 100 and 1000 between them. The paper judges by its criterion (the policy
# implied by the median values over runs, shown beside ours in REPORT.md); a check here uses ours, the fraction of
# runs whose own greedy path reaches the location at once, "solves" read as most runs (at least 0.5). Page numbers
# of the article were not verified (we could read Fig. 6's caption, not the paginated PDF). SR-TD's checks are the
# issue's reading of the SR-TD figures (latent learning only), whose captions we could not read; SR-MB's (adds the
# detour) and the model-based agent's wait for those agents (branch sr-agents).
russek-latent:
  source: Russek et al. 2017, PLOS Comput Biol 13(9) e1005768, Fig. 6a-d (latent-learning column)
  claim: >-
    With enough replay after the reward is found, Dyna-Q's values lead from the start to the newly rewarded
    location at once (latent learning solved); with too little replay they do not.
  checks:
  - text: Dyna-Q with 10000 replayed samples solves latent learning (Fig. 6b)
    metric: test.at_once
    a: Dyna-Q (replay 10000)/explore-10000
    op: at_least
    value: 0.5
  - text: Dyna-Q with 10 replayed samples does not solve latent learning (Fig. 6d)
    metric: test.at_once
    a: Dyna-Q (replay 10)/explore-10000
    op: at_most
    value: 0.5
  - text: more replay, more runs solve it at once (10000 against 10 samples)
    metric: test.at_once
    a: Dyna-Q (replay 10000)/explore-10000
    op: gt
    b: Dyna-Q (replay 10)/explore-10000
  - text: Q-learning does not solve latent learning (the project's expectation; no Q-learning panel in the paper)
    metric: test.at_once
    a: Q-learning/explore-10000
    op: at_most
    value: 0.5
  - text: SR-Dyna with 10000 replayed samples solves latent learning (Fig. 6a)
    metric: test.at_once
    a: SR-Dyna (replay 10000)/explore-10000
    op: at_least
    value: 0.5
  - text: SR-Dyna with 10 replayed samples still solves latent learning (Fig. 6c)
    metric: test.at_once
    a: SR-Dyna (replay 10)/explore-10000
    op: at_least
    value: 0.5
  - text: SR-TD solves latent learning after the exploration of the authors' SR-TD script (25000 steps; the issue's
      reading of the SR-TD figure, whose caption we could not read)
    metric: test.at_once
    a: SR-TD/explore-25000
    op: at_least
    value: 0.5
  - text: SR-TD solves latent learning after Dyna-Q's exploration (10000 steps)
    metric: test.at_once
    a: SR-TD/explore-10000
    op: at_least
    value: 0.5
    why:
      text: >-
        the exploration length: the same SR-TD after 25000 steps (the authors' SRTDmaze.m) reaches R1 at once. That
        after 10000 steps its M, learned by TD under the near-uniform policy of an agent with no reward, is still too
        rough for M w to point the way at every cell of the 19-move path is not measured
      tests:
      - text: with 25000 exploration steps instead of 10000, more SR-TD runs reach R1 at once
        metric: test.at_once
        a: SR-TD/explore-25000
        op: gt
        b: SR-TD/explore-10000
  - text: SR-MB solves latent learning (the issue's reading of the SR-MB figure; its caption not read)
    metric: test.at_once
    a: SR-MB/explore-10000
    op: at_least
    value: 0.5
  - text: the model-based agent (MBV) solves latent learning
    metric: test.at_once
    a: MBV/explore-10000
    op: at_least
    value: 0.5
  note: >-
    Phases and settings from the authors' dynaQmaze.m (SRTDmaze.m for the 25000-step exploration),
    test_params_dynaQ_high.m and test_params_SRDYNA_high.m (params.yaml states each).
russek-detour:
  source: Russek et al. 2017, PLOS Comput Biol 13(9) e1005768, Fig. 6a-d (detour column)
  claim: >-
    With enough replay after meeting the barrier, Dyna-Q's values take the detour from the start at once; with
    too little replay they do not.
  checks:
  - text: before the barrier, Dyna-Q (10000 replayed) has learned the direct route (the task's precondition)
    metric: learned.at_once
    a: Dyna-Q (replay 10000)
    op: at_least
    value: 0.5
  - text: Dyna-Q with 10000 replayed samples solves the detour (Fig. 6b)
    metric: detour.at_once
    a: Dyna-Q (replay 10000)
    op: at_least
    value: 0.5
  - text: Dyna-Q with 10 replayed samples does not solve the detour (Fig. 6d)
    metric: detour.at_once
    a: Dyna-Q (replay 10)
    op: at_most
    value: 0.5
  - text: more replay, more runs take the detour at once (10000 against 10 samples)
    metric: detour.at_once
    a: Dyna-Q (replay 10000)
    op: gt
    b: Dyna-Q (replay 10)
  - text: Q-learning does not solve the detour (the project's expectation)
    metric: detour.at_once
    a: Q-learning
    op: at_most
    value: 0.5
  - text: SR-Dyna with 10000 replayed samples solves the detour (Fig. 6a)
    metric: detour.at_once
    a: SR-Dyna (replay 10000)
    op: at_least
    value: 0.5
  - text: SR-Dyna with 10 replayed samples does not solve the detour (Fig. 6c, which names latent learning as the one
      task it still solves)
    metric: detour.at_once
    a: SR-Dyna (replay 10)
    op: at_most
    value: 0.5
  - text: SR-TD does not solve the detour (the issue's reading of the SR-TD figures; their captions not read)
    metric: detour.at_once
    a: SR-TD
    op: at_most
    value: 0.5
  - text: SR-MB solves the detour (the issue's reading of the SR-MB figure; its caption not read)
    metric: detour.at_once
    a: SR-MB
    op: at_least
    value: 0.5
  - text: the model-based agent (MBV) solves the detour
    metric: detour.at_once
    a: MBV
    op: at_least
    value: 0.5
  note: >-
    Phases and settings from the authors' dynaQdetour.m, test_params_dynaQ_high.m and test_params_SRDYNA_high.m
    (params.yaml states each).
russek-policy:
  source: Russek et al. 2017, PLOS Comput Biol 13(9) e1005768, Fig. 6a-d (policy-revaluation column)
  claim: >-
    With enough replay after the larger reward appears at R2, Dyna-Q's values lead from the start to R2 at once,
    off the route it had learned to R1; with too little replay they do not.
  checks:
  - text: before R2 is rewarded, Dyna-Q (10000 replayed) goes to R1 (the task's precondition)
    metric: learned.at_once
    a: Dyna-Q (replay 10000)
    op: at_least
    value: 0.5
  - text: Dyna-Q with 10000 replayed samples solves policy revaluation (Fig. 6b)
    metric: test.at_once
    a: Dyna-Q (replay 10000)
    op: at_least
    value: 0.5
  - text: Dyna-Q with 10 replayed samples does not solve policy revaluation (Fig. 6d)
    metric: test.at_once
    a: Dyna-Q (replay 10)
    op: at_most
    value: 0.5
  - text: more replay, more runs go to R2 at once (10000 against 10 samples)
    metric: test.at_once
    a: Dyna-Q (replay 10000)
    op: gt
    b: Dyna-Q (replay 10)
  - text: Q-learning does not solve policy revaluation (the project's expectation)
    metric: test.at_once
    a: Q-learning
    op: at_most
    value: 0.5
  - text: SR-Dyna with 10000 replayed samples solves policy revaluation (Fig. 6a)
    metric: test.at_once
    a: SR-Dyna (replay 10000)
    op: at_least
    value: 0.5
  - text: SR-Dyna with 10 replayed samples does not solve policy revaluation (Fig. 6c)
    metric: test.at_once
    a: SR-Dyna (replay 10)
    op: at_most
    value: 0.5
  - text: SR-TD does not solve policy revaluation (the issue's reading of the SR-TD figures; their captions not read)
    metric: test.at_once
    a: SR-TD
    op: at_most
    value: 0.5
  - text: SR-MB does not solve policy revaluation (the issue's reading of the SR-MB figure; its caption not read)
    metric: test.at_once
    a: SR-MB
    op: at_most
    value: 0.5
    why: >-
      a hypothesis from reading the authors' code, not measured: their SR-MB (agents/model_SRMB.m) computes M under a
      policy learned as a running average of the actions it took (policy_update, p_alpha 0.1), which the drops at R2
      leave unchanged at the start, so M w still leads to R1; our sr-mb computes M under its epsilon-greedy policy of
      the current Q and recomputes it whenever a greedy choice changes, a policy iteration that the 20 drops at R2
      carry back to the start
  - text: the model-based agent (MBV) solves policy revaluation
    metric: test.at_once
    a: MBV
    op: at_least
    value: 0.5
  note: >-
    Phases and settings from the authors' dynaQmaze.m, test_params_dynaQ_high.m and test_params_SRDYNA_high.m
    (params.yaml states each).
menezes-tolman-honzik:
  source: Menezes, Zeng & Cheng, PLOS Comput Biol (pcbi.1014131, uncorrected proof), abstract; Fig. 11
  claim: >-
    Exploration aligned with the future reward location improves reward learning compared to random, misdirected
    or no exploration (their deep SR and Dyna-DQN agents; judged here for the tabular Dyna-Q, SR-TD and SR-Dyna:
    fewer steps per rewarded trial after targeted pre-exposure).
  checks:
  - text: Dyna-Q learns faster after targeted pre-exposure than after continuous (random) pre-exposure
    metric: learning.mean_trial_steps
    a: Dyna-Q/targeted
    op: lt
    b: Dyna-Q/continuous
  - text: Dyna-Q learns faster after targeted pre-exposure than after mistargeted pre-exposure
    metric: learning.mean_trial_steps
    a: Dyna-Q/targeted
    op: lt
    b: Dyna-Q/mistargeted
    why: >-
      a hypothesis, measured only in part: in this maze (a tree with one-way doors) the first rewarded trial is a
      random walk of about 430 steps that already enters nearly every cell, so the model from pre-exposure adds
      little, while the extra pairs it holds dilute Dyna-Q's uniformly drawn planning updates. Measured: the gap
      shrinks with more planning (the Dyna-Q (k 200) curves); not measured: a maze whose first rewarded trial
      explores less, or prioritized planning
  - text: Dyna-Q learns faster after targeted pre-exposure than with none
    metric: learning.mean_trial_steps
    a: Dyna-Q/targeted
    op: lt
    b: Dyna-Q/none
    why: as for mistargeted pre-exposure (the check above)
  - text: SR-Dyna learns faster after targeted pre-exposure than after continuous (random) pre-exposure
    metric: learning.mean_trial_steps
    a: SR-Dyna/targeted
    op: lt
    b: SR-Dyna/continuous
  - text: SR-Dyna learns faster after targeted pre-exposure than after mistargeted pre-exposure
    metric: learning.mean_trial_steps
    a: SR-Dyna/targeted
    op: lt
    b: SR-Dyna/mistargeted
  - text: SR-Dyna learns faster after targeted pre-exposure than with none
    metric: learning.mean_trial_steps
    a: SR-Dyna/targeted
    op: lt
    b: SR-Dyna/none
  - text: >-
      SR-Dyna keeps the route it learns after continuous (random) pre-exposure: its greedy path still reaches G after
      the last learning trial in at least half the runs (not the paper's claim: a check that "recovered" and "trials to
      recover", which count the first trial that reaches, do not hide a route learnt and lost)
    metric: learning.kept
    a: SR-Dyna/continuous
    op: at_least
    value: 0.5
    why:
      text: >-
        the agent's behaviour, not a bug (the kernel equals tests/reference_agents.py bit for bit on this task,
        tools/srprobe_reference.py). In continuous (and mistargeted) pre-exposure G is a plain cell, so both the SR
        rows and the replay memory (G's pairs lead on into the maze, not to G's exit) count many entries into G per
        pass; once w[G] is learnt the values overshoot the reward (measured: mean over runs of max Q 4.9 after learning
        trial 4, where an exact SR gives at most 1; targeted: 0.79 after trial 3, 0.95 after trial 5), and the greedy
        walk then stops on a move into a wall, which leaves the agent in place (measured: in 36-40 of the 39-40 failing
        runs of 40 after each of trials 7-20). Why those self-loop pairs stay on top while the values come down (their
        greedy replay bootstraps from their own row, so they fall more slowly than the route's pairs) is a hypothesis,
        not ablated. Measured outside the pipeline with
        tools/srprobe_stuck.py and tools/srprobe.py (40 runs): clearing the memory or resetting G's rows at the start
        of learning alone does not prevent the loss, both together stop the steps per trial rising again; 50 replay
        steps per real step (not 10) recover the route by trial 19. The tests below measure that the route was learnt
        first, is kept when G ends every pre-exposure trial, and is kept by SR-MB, which holds the same stale model but
        no lagging SR rows
      tests:
      - text: SR-Dyna after continuous pre-exposure had learnt the route (its greedy path reached after some learning
          trial in at least 90% of runs)
        metric: learning.recovered
        a: SR-Dyna/continuous
        op: at_least
        value: 0.9
      - text: SR-Dyna after targeted pre-exposure (G ends every trial) keeps the route in at least 90% of runs
        metric: learning.kept
        a: SR-Dyna/targeted
        op: at_least
        value: 0.9
      - text: SR-MB after continuous pre-exposure, whose one-step model holds the same stale pairs of G but whose SR is
          the exact (I - gamma P)^-1 of it at every change (no lagging rows), keeps the route in at least 90% of runs
        metric: learning.kept
        a: SR-MB/continuous
        op: at_least
        value: 0.9
  - text: SR-TD learns faster after targeted pre-exposure than after continuous (random) pre-exposure
    metric: learning.mean_trial_steps
    a: SR-TD/targeted
    op: lt
    b: SR-TD/continuous
  - text: SR-TD learns faster after targeted pre-exposure than after mistargeted pre-exposure
    metric: learning.mean_trial_steps
    a: SR-TD/targeted
    op: lt
    b: SR-TD/mistargeted
  - text: SR-TD learns faster after targeted pre-exposure than with none
    metric: learning.mean_trial_steps
    a: SR-TD/targeted
    op: lt
    b: SR-TD/none
  note: >-
    Q-learning is a control: with no reward in pre-exposure its values stay 0, so pre-exposure cannot change its
    learning (its groups differ only in where the acting stream stands). SR-TD and SR-Dyna are the paper's own
    kind of agent (theirs a deep SR), in our tabular form over state-action pairs.
