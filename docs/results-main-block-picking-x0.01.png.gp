# cosil plot: redraw with  gnuplot results-main-block-picking-x0.01.png.gp
set terminal pngcairo size 1120,400 font "DejaVu Sans,10" noenhanced
set output "results-main-block-picking-x0.01.png"
set grid
set key noenhanced font ",8"
set multiplot layout 1,2 title "Block-Picking at 1 % (rho 0.2, B 32): every method, 4 seeds"
set title "block-picking"
set xlabel "environment steps"
set ylabel "success rate"
set key below left horizontal maxcols 2
set yrange [-0.02:1.02]
unset logscale y
plot "results-main-block-picking-x0.01.png.dat" index 0 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 0 using 1:2 with lines lw 2 lc rgb "#0072B2" title "adv-off (4 seeds)", \
     "results-main-block-picking-x0.01.png.dat" index 1 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#D55E00" fs transparent solid 0.18 noborder notitle, \
     '' index 1 using 1:2 with lines lw 2 lc rgb "#D55E00" title "bc+sac (4 seeds)", \
     "results-main-block-picking-x0.01.png.dat" index 2 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#009E73" fs transparent solid 0.18 noborder notitle, \
     '' index 2 using 1:2 with lines lw 2 lc rgb "#009E73" title "bc2sac (4 seeds)", \
     "results-main-block-picking-x0.01.png.dat" index 3 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#CC79A7" fs transparent solid 0.18 noborder notitle, \
     '' index 3 using 1:2 with lines lw 2 lc rgb "#CC79A7" title "cosil (4 seeds)", \
     "results-main-block-picking-x0.01.png.dat" index 4 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#E69F00" fs transparent solid 0.18 noborder notitle, \
     '' index 4 using 1:2 with lines lw 2 lc rgb "#E69F00" title "dagger (4 seeds)", \
     "results-main-block-picking-x0.01.png.dat" index 5 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#56B4E9" fs transparent solid 0.18 noborder notitle, \
     '' index 5 using 1:2 with lines lw 2 lc rgb "#56B4E9" title "sac (4 seeds)", \
     "results-main-block-picking-x0.01.png.dat" index 6 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#332288" fs transparent solid 0.18 noborder notitle, \
     '' index 6 using 1:2 with lines lw 2 lc rgb "#332288" title "sac, memory none (4 seeds)", \
     "results-main-block-picking-x0.01.png.dat" index 7 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#999933" fs transparent solid 0.18 noborder notitle, \
     '' index 7 using 1:2 with lines lw 2 lc rgb "#999933" title "td3 (4 seeds)", \
     1 with lines dt 2 lw 1.5 lc rgb "black" title "state expert", \
     0 with lines dt 3 lw 1.5 lc rgb "gray40" title "uniform random"
set title "block-picking"
set xlabel "environment steps"
set ylabel "return"
set key below left horizontal maxcols 2
set autoscale y
unset logscale y
plot "results-main-block-picking-x0.01.png.dat" index 8 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 8 using 1:2 with lines lw 2 lc rgb "#0072B2" title "adv-off (4 seeds)", \
     "results-main-block-picking-x0.01.png.dat" index 9 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#D55E00" fs transparent solid 0.18 noborder notitle, \
     '' index 9 using 1:2 with lines lw 2 lc rgb "#D55E00" title "bc+sac (4 seeds)", \
     "results-main-block-picking-x0.01.png.dat" index 10 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#009E73" fs transparent solid 0.18 noborder notitle, \
     '' index 10 using 1:2 with lines lw 2 lc rgb "#009E73" title "bc2sac (4 seeds)", \
     "results-main-block-picking-x0.01.png.dat" index 11 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#CC79A7" fs transparent solid 0.18 noborder notitle, \
     '' index 11 using 1:2 with lines lw 2 lc rgb "#CC79A7" title "cosil (4 seeds)", \
     "results-main-block-picking-x0.01.png.dat" index 12 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#E69F00" fs transparent solid 0.18 noborder notitle, \
     '' index 12 using 1:2 with lines lw 2 lc rgb "#E69F00" title "dagger (4 seeds)", \
     "results-main-block-picking-x0.01.png.dat" index 13 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#56B4E9" fs transparent solid 0.18 noborder notitle, \
     '' index 13 using 1:2 with lines lw 2 lc rgb "#56B4E9" title "sac (4 seeds)", \
     "results-main-block-picking-x0.01.png.dat" index 14 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#332288" fs transparent solid 0.18 noborder notitle, \
     '' index 14 using 1:2 with lines lw 2 lc rgb "#332288" title "sac, memory none (4 seeds)", \
     "results-main-block-picking-x0.01.png.dat" index 15 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#999933" fs transparent solid 0.18 noborder notitle, \
     '' index 15 using 1:2 with lines lw 2 lc rgb "#999933" title "td3 (4 seeds)", \
     1 with lines dt 2 lw 1.5 lc rgb "black" title "state expert", \
     0 with lines dt 3 lw 1.5 lc rgb "gray40" title "uniform random"
unset multiplot
