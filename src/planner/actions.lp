% GLAD behavior layer, the actions: the driving behaviors with their preconditions over the lane
% facts of a map (src/map/facts.rs). Joined with one of the two plan encodings: behaviors.lp (the
% plan as time steps, the model) or paths.lp (the plan as a path without time, its relaxation).
%
% Map facts:  lane(L).  length(L, M).  leftof(L2, L1).  lturn(L1, L2).  rturn(L1, L2).
%             passsignal(L1, L2).  next(L1, L2).

behavior(mergeleft; mergeright; turnleft; turnright; gostraight).
merge(mergeleft; mergeright).
turn(turnleft; turnright).

% Preconditions: which lane a behavior can reach from which (its effect is to be in that lane).
can(mergeleft, L1, L2)  :- leftof(L2, L1).
can(mergeright, L1, L2) :- leftof(L1, L2).
can(turnleft, L1, L2)   :- lturn(L1, L2).
can(turnright, L1, L2)  :- rturn(L1, L2).
can(gostraight, L1, L2) :- passsignal(L1, L2).
can(gostraight, L1, L2) :- next(L1, L2).
